//! The terrain store in PostgreSQL (`migrations/0003_terrains.sql`), over the job
//! store's pool: every replica on the database sees the same terrains, owners and
//! layers, so a job on a stored terrain runs wherever it is claimed.
//!
//! Concurrency between replicas is the database's: a grant takes the terrain's
//! row `FOR KEY SHARE` and inserts `ON CONFLICT DO NOTHING` (concurrent grants
//! are all kept), a revocation takes it `FOR UPDATE` (so revocations, and grants
//! against them, take turns) and deletes the terrain in the same transaction when
//! no owner is left. Layers reference their owner's row, so they go with it.

use super::postgres::PgStore;
use super::rows::StoreResult;
use super::terrain_rows::{
    GRID_FORMAT, GridHeader, Put, Revoked, TerrainResult, TerrainStore, TerrainStoreError,
    height_bytes, layer_bytes, layer_values,
};
use crate::jobs::layer_info::{LayerInfo, StoredLayer};
use crate::terrain::Grid;
use tokio_postgres::error::SqlState;

/// The largest heights one terrain row may hold: PostgreSQL keeps a `bytea` of
/// at most 1 GB (2^30 - 1 bytes), and a message to the server at most as much;
/// a MiB is left for the rest of the row and the message. That is 134,086,656
/// cells (about 11,579 x 11,579) at 8 bytes each.
pub const MAX_HEIGHT_BYTES: usize = (1 << 30) - (1 << 20);

/// Gives `$2` access to terrain `$1` if it is stored (and keeps it stored until
/// this transaction ends); answers (stored, granted now).
const GRANT: &str = "WITH t AS (SELECT id FROM terrains WHERE id = $1 FOR KEY SHARE),
     g AS (INSERT INTO terrain_owners (terrain_id, owner) SELECT id, $2 FROM t
           ON CONFLICT DO NOTHING RETURNING 1)
     SELECT EXISTS (SELECT 1 FROM t), EXISTS (SELECT 1 FROM g)";

const INSERT_TERRAIN: &str =
    "INSERT INTO terrains (id, format, rows, cols, cell_size, origin_x, origin_y, crs, heights)
     VALUES ($1, $2, $3, $4, $5, $6, $7, $8::text::jsonb, $9) ON CONFLICT (id) DO NOTHING";

/// How often a put retries when a concurrent revocation deleted the terrain
/// between its insert and its grant (each retry inserts it again).
const PUT_TRIES: usize = 3;

/// Refuses heights over [`MAX_HEIGHT_BYTES`] before anything is sent.
pub fn check_size(cells: usize) -> TerrainResult<()> {
    let bytes = cells.saturating_mul(8);
    if bytes > MAX_HEIGHT_BYTES {
        return Err(TerrainStoreError::TooLarge {
            bytes,
            limit: MAX_HEIGHT_BYTES,
        });
    }
    Ok(())
}

fn owned(id: &str, owner: &str) -> (String, String) {
    (id.to_string(), owner.to_string())
}

impl TerrainStore for PgStore {
    fn put_terrain(&self, owner: &str, id: &str, grid: &Grid) -> TerrainResult<Put> {
        // Content already stored (by any replica) is granted without sending it.
        let (i, o) = owned(id, owner);
        let (present, granted) = self.with(move |c| async move {
            let r = c.query_one(GRANT, &[&i, &o]).await?;
            Ok((r.get::<_, bool>(0), r.get::<_, bool>(1)))
        })?;
        if present {
            return Ok(Put {
                created: false,
                granted,
            });
        }
        check_size(grid.len())?;
        let h = GridHeader::of(id, grid);
        let crs = h
            .crs
            .as_ref()
            .map(|c| serde_json::to_string(c).expect("a CRS serializes"));
        let heights = height_bytes(grid);
        let (i, o) = owned(id, owner);
        let put = self.with(move |mut c| async move {
            for _ in 0..PUT_TRIES {
                let tx = c.transaction().await?;
                let n = tx
                    .execute(
                        INSERT_TERRAIN,
                        &[
                            &i,
                            &GRID_FORMAT,
                            &(h.rows as i64),
                            &(h.cols as i64),
                            &h.cell_size,
                            &h.origin[0],
                            &h.origin[1],
                            &crs,
                            &heights,
                        ],
                    )
                    .await?;
                let r = tx.query_one(GRANT, &[&i, &o]).await?;
                if r.get::<_, bool>(0) {
                    tx.commit().await?;
                    return Ok(Some(Put {
                        created: n == 1,
                        granted: r.get(1),
                    }));
                }
                // Deleted by a revocation that committed after the insert found it.
                tx.rollback().await?;
            }
            Ok(None)
        })?;
        put.ok_or_else(|| TerrainStoreError::Damaged {
            id: id.to_string(),
            place: "the terrains table".into(),
            why: format!("deleted by concurrent revocations {PUT_TRIES} times while stored"),
        })
    }

    fn get_terrain(&self, id: &str) -> TerrainResult<Option<Grid>> {
        let i = id.to_string();
        let row = self.with(move |c| async move {
            let st = c
                .prepare_cached(
                    "SELECT format, rows, cols, cell_size, origin_x, origin_y, crs::text, heights
                     FROM terrains WHERE id = $1",
                )
                .await?;
            Ok(c.query_opt(&st, &[&i]).await?)
        })?;
        let Some(r) = row else { return Ok(None) };
        let place = "its row in the terrains table";
        let damaged = |why: String| TerrainStoreError::Damaged {
            id: id.to_string(),
            place: place.into(),
            why,
        };
        let (rows, cols): (i64, i64) = (r.get(1), r.get(2));
        let crs = r
            .get::<_, Option<String>>(6)
            .map(|t| serde_json::from_str(&t))
            .transpose()
            .map_err(|e| damaged(format!("crs: {e}")))?;
        let header = GridHeader {
            format: r.get(0),
            id: id.to_string(),
            rows: usize::try_from(rows).map_err(|_| damaged(format!("rows = {rows}")))?,
            cols: usize::try_from(cols).map_err(|_| damaged(format!("cols = {cols}")))?,
            cell_size: r.get(3),
            origin: [r.get(4), r.get(5)],
            crs,
        };
        let heights: &[u8] = r.get(7);
        header.grid(id, heights, place).map(Some)
    }

    fn owns(&self, id: &str, owner: &str) -> TerrainResult<bool> {
        let (i, o) = owned(id, owner);
        Ok(self.with(move |c| async move {
            let st = c
                .prepare_cached(
                    "SELECT EXISTS (SELECT 1 FROM terrain_owners WHERE terrain_id = $1 AND owner = $2)",
                )
                .await?;
            Ok(c.query_one(&st, &[&i, &o]).await?.get(0))
        })?)
    }

    fn revoke(&self, id: &str, owner: &str) -> TerrainResult<Revoked> {
        let (i, o) = owned(id, owner);
        Ok(self.with(move |mut c| async move {
            let tx = c.transaction().await?;
            let locked = tx
                .query_opt("SELECT 1 FROM terrains WHERE id = $1 FOR UPDATE", &[&i])
                .await?;
            let gone = match locked {
                None => 0,
                // The owner's layers go with its row (ON DELETE CASCADE).
                Some(_) => {
                    tx.execute(
                        "DELETE FROM terrain_owners WHERE terrain_id = $1 AND owner = $2",
                        &[&i, &o],
                    )
                    .await?
                }
            };
            if gone == 0 {
                tx.rollback().await?;
                return Ok(Revoked::NotOwner);
            }
            let last = tx
                .execute(
                    "DELETE FROM terrains WHERE id = $1
                     AND NOT EXISTS (SELECT 1 FROM terrain_owners WHERE terrain_id = $1)",
                    &[&i],
                )
                .await?;
            tx.commit().await?;
            Ok(if last == 1 {
                Revoked::Last
            } else {
                Revoked::Shared
            })
        })?)
    }

    fn put_layer(&self, id: &str, owner: &str, layer: &StoredLayer) -> TerrainResult<bool> {
        let (i, o) = owned(id, owner);
        let name = layer.info.name.clone();
        let info = serde_json::to_string(&layer.info).expect("a layer info serializes");
        let values = layer_bytes(&layer.values);
        let inserted: StoreResult<Option<bool>> = self.with(move |c| async move {
            let res = c
                .query_one(
                    "INSERT INTO layers (terrain_id, owner, name, info, cell_values)
                     VALUES ($1, $2, $3, $4::text::jsonb, $5)
                     ON CONFLICT (terrain_id, owner, name)
                     DO UPDATE SET info = EXCLUDED.info, cell_values = EXCLUDED.cell_values
                     RETURNING xmax = 0",
                    &[&i, &o, &name, &info, &values],
                )
                .await;
            match res {
                Ok(r) => Ok(Some(r.get(0))),
                // The owner's row is gone: access was revoked meanwhile.
                Err(e) if e.code() == Some(&SqlState::FOREIGN_KEY_VIOLATION) => Ok(None),
                Err(e) => Err(e.into()),
            }
        });
        inserted?.ok_or_else(|| TerrainStoreError::NotOwner {
            id: id.into(),
            owner: owner.into(),
        })
    }

    fn get_layer(&self, id: &str, owner: &str, name: &str) -> TerrainResult<Option<StoredLayer>> {
        let (i, o) = owned(id, owner);
        let n = name.to_string();
        let row = self.with(move |c| async move {
            let st = c
                .prepare_cached(
                    "SELECT info::text, cell_values FROM layers
                     WHERE terrain_id = $1 AND owner = $2 AND name = $3",
                )
                .await?;
            Ok(c.query_opt(&st, &[&i, &o, &n]).await?)
        })?;
        let Some(r) = row else { return Ok(None) };
        let damaged = |why: String| TerrainStoreError::Damaged {
            id: id.to_string(),
            place: format!("layer {name} in the layers table"),
            why,
        };
        let info: LayerInfo =
            serde_json::from_str(r.get(0)).map_err(|e| damaged(format!("info: {e}")))?;
        let bytes: &[u8] = r.get(1);
        let values = layer_values(bytes)
            .ok_or_else(|| damaged(format!("{} bytes are not whole f32s", bytes.len())))?;
        Ok(Some(StoredLayer { info, values }))
    }

    fn list_layers(&self, id: &str, owner: &str) -> TerrainResult<Vec<LayerInfo>> {
        let (i, o) = owned(id, owner);
        let texts: Vec<String> = self.with(move |c| async move {
            let st = c
                .prepare_cached(
                    "SELECT info::text FROM layers WHERE terrain_id = $1 AND owner = $2 ORDER BY name",
                )
                .await?;
            let rows = c.query(&st, &[&i, &o]).await?;
            Ok(rows.iter().map(|r| r.get(0)).collect())
        })?;
        // As with files, a description that no longer reads is left out.
        Ok(texts
            .iter()
            .filter_map(|t| serde_json::from_str(t).ok())
            .collect())
    }

    fn delete_layer(&self, id: &str, owner: &str, name: &str) -> TerrainResult<bool> {
        let (i, o) = owned(id, owner);
        let n = name.to_string();
        Ok(self.with(move |c| async move {
            let gone = c
                .execute(
                    "DELETE FROM layers WHERE terrain_id = $1 AND owner = $2 AND name = $3",
                    &[&i, &o, &n],
                )
                .await?;
            Ok(gone == 1)
        })?)
    }

    fn layer_exists(&self, id: &str, owner: &str, name: &str) -> TerrainResult<bool> {
        let (i, o) = owned(id, owner);
        let n = name.to_string();
        Ok(self.with(move |c| async move {
            let st = c
                .prepare_cached(
                    "SELECT EXISTS (SELECT 1 FROM layers WHERE terrain_id = $1 AND owner = $2 AND name = $3)",
                )
                .await?;
            Ok(c.query_one(&st, &[&i, &o, &n]).await?.get(0))
        })?)
    }

    fn layer_count(&self, id: &str, owner: &str) -> TerrainResult<usize> {
        let (i, o) = owned(id, owner);
        let n: i64 = self.with(move |c| async move {
            let st = c
                .prepare_cached("SELECT count(*) FROM layers WHERE terrain_id = $1 AND owner = $2")
                .await?;
            Ok(c.query_one(&st, &[&i, &o]).await?.get(0))
        })?;
        Ok(n as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heights_over_a_bytea_are_refused_before_sending() {
        assert!(check_size(MAX_HEIGHT_BYTES / 8).is_ok());
        assert!(matches!(
            check_size(MAX_HEIGHT_BYTES / 8 + 1),
            Err(TerrainStoreError::TooLarge { .. })
        ));
        assert!(check_size(usize::MAX).is_err());
    }
}
