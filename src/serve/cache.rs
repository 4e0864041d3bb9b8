//! Pages kept until what they show changes: each entry is drawn once for a version of its data
//! (a sweep's count of ended jobs, which every commit changes), and while it is drawn the
//! other requests for it wait for that drawing rather than draw it again, so that twenty
//! readers of a running sweep cost one drawing per commit.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

/// Entries kept at most; beyond, the cache starts afresh (pages are cheap to draw once).
const MOST_ENTRIES: usize = 512;

type Slot = Arc<tokio::sync::Mutex<Option<(i64, Arc<String>)>>>;

/// Drawn pages by key.
#[derive(Default)]
pub struct Cache {
    entries: Mutex<HashMap<String, Slot>>,
}

impl Cache {
    /// The page `key` at `version`: the one kept if it is of that version, else `draw`'s.
    pub async fn get_or_draw<E>(
        &self,
        key: String,
        version: i64,
        draw: impl AsyncFnOnce() -> Result<String, E>,
    ) -> Result<Arc<String>, E> {
        let slot = {
            let mut entries = self.entries.lock().unwrap_or_else(|e| e.into_inner());
            if entries.len() >= MOST_ENTRIES && !entries.contains_key(&key) {
                entries.clear();
            }
            Arc::clone(entries.entry(key).or_default())
        };
        let mut kept = slot.lock().await;
        if let Some((at, page)) = kept.as_ref()
            && *at == version
        {
            return Ok(Arc::clone(page));
        }
        let page = Arc::new(draw().await?);
        *kept = Some((version, Arc::clone(&page)));
        Ok(page)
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
            assert_eq!(
                *cache.get_or_draw("a".into(), 1, draw).await.unwrap(),
                "page 1"
            );
            assert_eq!(
                *cache.get_or_draw("a".into(), 1, draw).await.unwrap(),
                "page 1"
            );
            assert_eq!(
                *cache.get_or_draw("a".into(), 2, draw).await.unwrap(),
                "page 2"
            );
            assert_eq!(
                *cache.get_or_draw("b".into(), 2, draw).await.unwrap(),
                "page 3"
            );
            assert_eq!(drawn.get(), 3);
        });
    }
}
