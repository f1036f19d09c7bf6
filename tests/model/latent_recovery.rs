//! learn (Eq. 4): Theta recovered from scenes whose poses are latent.
