//! What a long job tells whoever watches it. The library knows no terminal: the CLI
//! draws this with indicatif, Python and tests ignore it ([`Silent`]).

/// A watcher of a long job: its stages by name, and its count of steps done. Every
/// method has a default that does nothing, so a watcher takes what it wants.
pub trait Progress: Sync {
    /// A stage starts (`reading the scan`, `perceiving: ...`).
    fn stage(&self, _what: &str) {}
    /// The job has `total` steps (rooms to load, tasks to run).
    fn set_total(&self, _total: u64) {}
    /// `n` more steps are done.
    fn advance(&self, _n: u64) {}
}

/// Nobody watches.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Progress for Silent {}

/// A closure that hears each stage's name.
impl<F: Fn(&str) + Sync> Progress for F {
    fn stage(&self, what: &str) {
        self(what)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicU64, Ordering};
    use std::sync::Mutex;

    #[derive(Default)]
    struct Counter {
        total: AtomicU64,
        done: AtomicU64,
    }

    impl Progress for Counter {
        fn set_total(&self, total: u64) {
            self.total.store(total, Ordering::Relaxed);
        }
        fn advance(&self, n: u64) {
            self.done.fetch_add(n, Ordering::Relaxed);
        }
    }

    #[test]
    fn a_closure_hears_stages_and_a_counter_counts() {
        let heard = Mutex::new(Vec::new());
        let f = |s: &str| heard.lock().unwrap().push(s.to_string());
        let p: &dyn Progress = &f;
        p.stage("reading");
        p.advance(3); // a closure ignores counts
        assert_eq!(*heard.lock().unwrap(), ["reading"]);
        let c = Counter::default();
        c.set_total(4);
        c.advance(1);
        c.advance(2);
        c.stage("ignored");
        assert_eq!(c.total.load(Ordering::Relaxed), 4);
        assert_eq!(c.done.load(Ordering::Relaxed), 3);
        Silent.advance(1);
    }
}
