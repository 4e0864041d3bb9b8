//! Pages kept until what they show changes: each entry is drawn once for a version of its data
//! (a sweep's count of ended jobs, which every commit changes), and while it is drawn the
//! other requests for it wait for that drawing rather than draw it again. A page is drawn at
//! most once every [`FRESH_FOR`], however often its sweep commits, so that twenty readers of a
//! running sweep cost one drawing every two seconds: as often as the page refreshes itself.

use axum::body::Bytes;
use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Entries kept at most; beyond, the cache starts afresh (pages are cheap to draw once).
const MOST_ENTRIES: usize = 512;

/// A page drawn this recently is shown whatever its version: the page's own refresh period.
pub const FRESH_FOR: Duration = Duration::from_secs(2);

type Slot = Arc<tokio::sync::Mutex<Option<Kept>>>;

/// A drawn page: its version, when it was drawn, its bytes.
struct Kept {
    version: i64,
    drawn: Instant,
    page: Bytes,
}

/// Drawn pages by key.
#[derive(Default)]
pub struct Cache {
    entries: Mutex<HashMap<String, Slot>>,
}

impl Cache {
    /// The page `key` at `version`: the one kept if it is of that version, else `draw`'s.
    /// Kept as bytes, so that answering with it copies nothing.
    pub async fn get_or_draw<E>(
        &self,
        key: String,
        version: i64,
        draw: impl AsyncFnOnce() -> Result<String, E>,
    ) -> Result<Bytes, E> {
        let slot = {
            let mut entries = self.entries.lock().unwrap_or_else(|e| e.into_inner());
            if entries.len() >= MOST_ENTRIES && !entries.contains_key(&key) {
                entries.clear();
            }
            Arc::clone(entries.entry(key).or_default())
        };
        let mut kept = slot.lock().await;
        if let Some(k) = kept.as_ref()
            && (k.version == version || k.drawn.elapsed() < FRESH_FOR)
        {
            return Ok(k.page.clone());
        }
        let page = Bytes::from(draw().await?);
        *kept = Some(Kept {
            version,
            drawn: Instant::now(),
            page: page.clone(),
        });
        Ok(page)
    }
}

/// Stored definitions as parsed, by their hash: parsing one (its bird, its polar's spline)
/// costs about a tenth of a second, which a page pays once.
#[derive(Default)]
pub struct Definitions {
    parsed: Mutex<HashMap<String, Arc<crate::sweep::SweepDefinition>>>,
    formulations: Mutex<HashMap<String, Option<crate::stored::Formulation>>>,
}

impl Definitions {
    /// The stored sweep that is `sweep` in the other power formulation, among `sweeps`
    /// ([`crate::stored::formulation_twin`]'s rule, each definition read once).
    pub fn twin<'a>(
        &self,
        sweep: &crate::store::StoredSweep,
        sweeps: &'a [crate::store::StoredSweep],
    ) -> Option<&'a crate::store::StoredSweep> {
        let mut known = self.formulations.lock().unwrap_or_else(|e| e.into_inner());
        if known.len() >= MOST_ENTRIES {
            known.clear();
        }
        crate::stored::twin_by(sweep, sweeps, |s| {
            known
                .entry(s.definition_hash.clone())
                .or_insert_with(|| crate::stored::Formulation::of(&s.definition_json))
                .clone()
        })
    }

    /// The definition of the stored sweep `sweep`.
    pub fn of(
        &self,
        sweep: &crate::store::StoredSweep,
    ) -> crate::Result<Arc<crate::sweep::SweepDefinition>> {
        let hash = &sweep.definition_hash;
        if let Some(found) = self
            .parsed
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(hash)
        {
            return Ok(Arc::clone(found));
        }
        let parsed = Arc::new(crate::sweep::SweepDefinition::from_canonical_json(
            &sweep.definition_json,
        )?);
        let mut parsed_all = self.parsed.lock().unwrap_or_else(|e| e.into_inner());
        if parsed_all.len() >= MOST_ENTRIES {
            parsed_all.clear();
        }
        parsed_all.insert(hash.clone(), Arc::clone(&parsed));
        Ok(parsed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_page_is_drawn_once_per_version() {
        let runtime = tokio::runtime::Builder::new_current_thread()
            .build()
            .unwrap();
        runtime.block_on(async {
            let cache = Cache::default();
            let drawn = std::cell::Cell::new(0);
            let draw = async || {
                drawn.set(drawn.get() + 1);
                Ok::<_, ()>(format!("page {}", drawn.get()))
            };
            let page = async |key: &str, version| {
                let bytes = cache.get_or_draw(key.into(), version, draw).await.unwrap();
                String::from_utf8(bytes.to_vec()).unwrap()
            };
            assert_eq!(page("a", 1).await, "page 1");
            assert_eq!(page("a", 1).await, "page 1");
            // A new version within the page's refresh period keeps the page drawn.
            assert_eq!(page("a", 2).await, "page 1");
            assert_eq!(page("b", 2).await, "page 2");
            std::thread::sleep(FRESH_FOR);
            assert_eq!(page("a", 3).await, "page 3");
            assert_eq!(page("a", 3).await, "page 3");
            assert_eq!(drawn.get(), 3);
        });
    }
}
