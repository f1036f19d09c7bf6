//! The flag that sets each validated setting, so that an error from a library
//! constructor or `validate` can name what the user typed: the command line's and a
//! manifest line's flags are the same.

use crate::Error;

/// Setting name (as in [`Error::Invalid`]) and its flag.
pub const SETTING_FLAGS: [(&str, &str); 10] = [
    ("downsample", "--voxel"),
    ("up", "--up"),
    ("single_view", "--single-view"),
    ("max_points", "--max-points"),
    ("units_scale", "--units"),
    ("folds", "--folds"),
    ("iterations", "--iterations"),
    ("rooms", "--rooms"),
    ("resolution", "--resolution"),
    ("method", "--method"),
];

/// `"FLAG: problem"` for an invalid setting that a flag sets; None for any other error.
pub fn flag_message(e: &Error) -> Option<String> {
    match e {
        Error::Invalid { name, .. } => {
            let (_, flag) = SETTING_FLAGS.iter().find(|(s, _)| s == name)?;
            Some(as_flag(flag, e))
        }
        _ => None,
    }
}

/// `"FLAG: problem"` for an invalid setting, whatever its name (the caller knows the
/// flag); any other error as it prints.
pub fn as_flag(flag: &str, e: &Error) -> String {
    match e {
        // Escaped as Display escapes it.
        Error::Invalid { problem, .. } => format!(
            "{flag}: {}",
            crate::error::escape_text(problem, crate::error::MAX_SHOWN)
        ),
        _ => e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_invalid_setting_is_shown_as_its_flag() {
        let e = Error::invalid("downsample", "must be between 0.001 and 0.5 metres, got 0");
        assert_eq!(
            flag_message(&e).as_deref(),
            Some("--voxel: must be between 0.001 and 0.5 metres, got 0")
        );
        assert_eq!(flag_message(&Error::invalid("alpha", "x")), None);
        assert_eq!(
            as_flag("--methods", &Error::invalid("method", "no")),
            "--methods: no"
        );
    }
}
