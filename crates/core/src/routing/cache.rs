//! A cache of per-profile artefacts (energy profiles, customized metrics), bounded in
//! bytes with least-recently-used eviction, pinned entries, and one build per key: when
//! several requests ask for the same new key at once, one builds and the others wait for
//! its result instead of building it again.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

type Cell<T> = Arc<Mutex<Option<Arc<T>>>>;

struct Slot<T> {
    cell: Cell<T>,
    last_used: u64,
    /// Accounted bytes (0 until built).
    bytes: usize,
    pinned: bool,
}

struct Inner<T> {
    slots: HashMap<String, Slot<T>>,
    tick: u64,
    bytes: usize,
}

/// See the module documentation.
pub struct ByteLru<T> {
    inner: Mutex<Inner<T>>,
    budget_bytes: usize,
}

impl<T> std::fmt::Debug for ByteLru<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let inner = lock(&self.inner);
        f.debug_struct("ByteLru")
            .field("entries", &inner.slots.len())
            .field("bytes", &inner.bytes)
            .field("budget_bytes", &self.budget_bytes)
            .finish()
    }
}

fn lock<U>(m: &Mutex<U>) -> MutexGuard<'_, U> {
    // A panic elsewhere while holding the lock leaves usable data.
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

impl<T> ByteLru<T> {
    pub fn new(budget_bytes: usize) -> Self {
        Self {
            inner: Mutex::new(Inner {
                slots: HashMap::new(),
                tick: 0,
                bytes: 0,
            }),
            budget_bytes,
        }
    }

    /// The value of `key`, built by `build` on first use. `pinned` entries are never
    /// evicted. A failed build caches nothing.
    pub fn get_or_try_build<E>(
        &self,
        key: &str,
        pinned: bool,
        build: impl FnOnce() -> Result<T, E>,
        bytes_of: impl FnOnce(&T) -> usize,
    ) -> Result<Arc<T>, E> {
        let cell = {
            let mut inner = lock(&self.inner);
            inner.tick += 1;
            let tick = inner.tick;
            let slot = inner.slots.entry(key.to_owned()).or_insert_with(|| Slot {
                cell: Arc::new(Mutex::new(None)),
                last_used: tick,
                bytes: 0,
                pinned,
            });
            slot.last_used = tick;
            slot.pinned |= pinned;
            Arc::clone(&slot.cell)
        };
        // Held while building: concurrent callers for this key wait here.
        let mut value = lock(&cell);
        if let Some(v) = value.as_ref() {
            return Ok(Arc::clone(v));
        }
        let built = Arc::new(build()?);
        let bytes = bytes_of(&built);
        *value = Some(Arc::clone(&built));
        drop(value);
        self.account(key, &cell, bytes);
        Ok(built)
    }

    /// Records the size of a fresh entry and evicts the least recently used others until
    /// the budget holds (pinned entries and the fresh one stay).
    fn account(&self, key: &str, cell: &Cell<T>, bytes: usize) {
        let mut inner = lock(&self.inner);
        match inner.slots.get_mut(key) {
            // Evicted meanwhile, or replaced by a newer slot: not ours to count.
            Some(slot) if Arc::ptr_eq(&slot.cell, cell) && slot.bytes == 0 => {
                slot.bytes = bytes;
            }
            _ => return,
        }
        inner.bytes += bytes;
        while inner.bytes > self.budget_bytes {
            let victim = inner
                .slots
                .iter()
                .filter(|(k, s)| !s.pinned && s.bytes > 0 && k.as_str() != key)
                .min_by_key(|(_, s)| s.last_used)
                .map(|(k, _)| k.clone());
            let Some(victim) = victim else { break };
            if let Some(slot) = inner.slots.remove(&victim) {
                inner.bytes -= slot.bytes;
            }
        }
    }

    /// Entries held (built or being built).
    pub fn len(&self) -> usize {
        lock(&self.inner).slots.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Bytes of the built entries.
    pub fn bytes(&self) -> usize {
        lock(&self.inner).bytes
    }

    pub fn contains(&self, key: &str) -> bool {
        lock(&self.inner).slots.contains_key(key)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::convert::Infallible;
    use std::sync::atomic::{AtomicUsize, Ordering};

    fn get(c: &ByteLru<usize>, key: &str, pinned: bool, bytes: usize) -> Arc<usize> {
        c.get_or_try_build::<Infallible>(key, pinned, || Ok(bytes), |&b| b)
            .unwrap()
    }

    #[test]
    fn evicts_least_recently_used_within_budget() {
        let c = ByteLru::new(100);
        get(&c, "a", false, 40);
        get(&c, "b", false, 40);
        get(&c, "a", false, 40); // a is now more recent than b
        get(&c, "c", false, 40); // over budget: b goes
        assert!(c.contains("a") && c.contains("c") && !c.contains("b"));
        assert_eq!(c.bytes(), 80);
    }

    #[test]
    fn pinned_entries_stay() {
        let c = ByteLru::new(50);
        get(&c, "time", true, 40);
        for i in 0..10 {
            get(&c, &format!("p{i}"), false, 30);
        }
        assert!(c.contains("time"));
        assert!(c.bytes() <= 40 + 30);
    }

    #[test]
    fn one_build_per_key_under_concurrency() {
        let c = Arc::new(ByteLru::new(1 << 20));
        let builds = Arc::new(AtomicUsize::new(0));
        let handles: Vec<_> = (0..8)
            .map(|_| {
                let (c, builds) = (Arc::clone(&c), Arc::clone(&builds));
                std::thread::spawn(move || {
                    c.get_or_try_build::<Infallible>(
                        "same",
                        false,
                        || {
                            builds.fetch_add(1, Ordering::SeqCst);
                            std::thread::sleep(std::time::Duration::from_millis(50));
                            Ok(7usize)
                        },
                        |_| 8,
                    )
                    .unwrap()
                })
            })
            .collect();
        for h in handles {
            assert_eq!(*h.join().unwrap(), 7);
        }
        assert_eq!(builds.load(Ordering::SeqCst), 1);
    }

    #[test]
    fn a_failed_build_is_not_cached() {
        let c: ByteLru<usize> = ByteLru::new(100);
        assert!(c.get_or_try_build("k", false, || Err("no"), |_| 1).is_err());
        assert_eq!(*get(&c, "k", false, 5), 5);
    }
}
