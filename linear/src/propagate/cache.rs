//! The per-step-size cache of discretisations (least recently used evicted).



use crate::LinearError;

use super::CACHE_CAPACITY;


#[derive(Debug, Clone)]
pub(super) struct Cache<T> {
    pub(super) entries: Vec<(u64, u64, T)>,
    pub(super) last: usize,
    pub(super) clock: u64,
}

impl<T> Default for Cache<T> {
    fn default() -> Self {
        Cache {
            entries: Vec::with_capacity(CACHE_CAPACITY),
            last: 0,
            clock: 0,
        }
    }
}

impl<T> Cache<T> {
    /// The entry for `h` (keyed by its bits), computed by `make` if absent.
    #[inline]
    pub(super) fn get_or_insert(
        &mut self,
        h: f64,
        make: impl FnOnce(f64) -> Result<T, LinearError>,
    ) -> Result<&T, LinearError> {
        let key = h.to_bits();
        self.clock += 1;
        let idx = if self.entries.get(self.last).is_some_and(|e| e.0 == key) {
            self.last
        } else if let Some(i) = self.entries.iter().position(|e| e.0 == key) {
            i
        } else {
            let value = make(h)?;
            if self.entries.len() < CACHE_CAPACITY {
                self.entries.push((key, 0, value));
                self.entries.len() - 1
            } else {
                let oldest = (0..self.entries.len())
                    .min_by_key(|&i| self.entries[i].1)
                    .unwrap_or(0);
                self.entries[oldest] = (key, 0, value);
                oldest
            }
        };
        self.last = idx;
        self.entries[idx].1 = self.clock;
        Ok(&self.entries[idx].2)
    }
}
