//! One suite for every terrain store (`jobs::store::TerrainStore`): in memory,
//! files under a data dir, and PostgreSQL (a database of its own per test; skipped
//! without a server unless `ROVER_PLANNER_PG_TESTS=1`). Each check runs on all
//! three, so they keep terrains, owners and layers the same way.

use rover_planner::jobs::layer_info::{LayerInfo, StoredLayer};
use rover_planner::jobs::store::{
    FilesTerrainStore, MemoryTerrainStore, PgStore, Put, Revoked, TerrainStore, TerrainStoreError,
};
use rover_planner::terrain::crs::Crs;
use rover_planner::terrain::{Grid, content_id};
use std::path::PathBuf;
use std::sync::Arc;

mod pg_support;
use pg_support::{TestDb, admin, admin_url};

/// Overwrites a stored terrain's heights behind the store's back.
type Damage = Box<dyn Fn(&str)>;

/// A store under test, what keeps it alive, and how to damage a stored
/// terrain's heights (`None` where nothing can be damaged).
struct Subject {
    name: &'static str,
    store: Arc<dyn TerrainStore>,
    damage: Option<Damage>,
    _keep: Box<dyn std::any::Any>,
}

fn subjects() -> Vec<Subject> {
    let mut out = vec![Subject {
        name: "memory",
        store: Arc::new(MemoryTerrainStore::new()),
        damage: None,
        _keep: Box::new(()),
    }];
    let dir = tempfile::tempdir().unwrap();
    let terrains: PathBuf = dir.path().join("terrains");
    let damaged_at = terrains.clone();
    out.push(Subject {
        name: "files",
        store: Arc::new(FilesTerrainStore::new(terrains, dir.path().join("layers"))),
        damage: Some(Box::new(move |id| {
            let path = damaged_at.join(format!("{id}.f64"));
            let len = std::fs::metadata(&path).unwrap().len() as usize;
            std::fs::write(path, vec![0u8; len]).unwrap();
        })),
        _keep: Box::new(dir),
    });
    if let Some(admin_url) = admin_url() {
        let db = TestDb::new(&admin_url);
        let url = db.url.clone();
        out.push(Subject {
            name: "postgres",
            store: Arc::new(PgStore::connect(&db.url).unwrap()),
            damage: Some(Box::new(move |id| {
                // Same length, other heights: only the id derived again tells.
                admin(
                    &url,
                    &format!(
                        "UPDATE terrains SET heights = decode(repeat('00', length(heights)), 'hex') WHERE id = '{id}'"
                    ),
                );
            })),
            _keep: Box::new(db),
        });
    }
    out
}

/// A grid with a missing cell, a negative zero and a CRS, so that a round trip
/// must keep NaN, signs and the georeference.
fn grid(k: f64) -> Grid {
    let mut g = Grid::from_fn(9, 13, 2.5, [100.25, -7.5], |x, y| k * x - 0.37 * y + 0.1)
        .unwrap()
        .with_crs(Some(Crs::epsg(32633).unwrap()));
    g.set_missing(17);
    let mut heights = g.heights().to_vec();
    heights[3] = -0.0;
    Grid::new(g.rows(), g.cols(), g.cell_size(), g.origin(), heights)
        .unwrap()
        .with_crs(g.crs().cloned())
}

fn put(s: &Subject, owner: &str, g: &Grid) -> (String, Put) {
    let id = content_id(g);
    let p = s.store.put_terrain(owner, &id, g).unwrap();
    (id, p)
}

fn layer(name: &str, values: Vec<f32>) -> StoredLayer {
    StoredLayer {
        info: LayerInfo {
            name: name.into(),
            kind: "uploaded".into(),
            min: Some(0.125),
            max: Some(1e-7),
            nan_count: Some(values.iter().filter(|v| v.is_nan()).count()),
            coverage: Some(0.1 + 0.2),
            source: None,
            uploaded_at: Some("2026-12-25T05:00:00.123Z".into()),
        },
        values: values.into(),
    }
}

#[test]
fn a_terrain_comes_back_bit_for_bit() {
    for s in subjects() {
        let g = grid(0.3);
        let (id, p) = put(&s, "alice", &g);
        assert_eq!(
            p,
            Put {
                created: true,
                granted: true
            },
            "{}",
            s.name
        );
        let back = s.store.get_terrain(&id).unwrap().expect(s.name);
        assert_eq!(
            (back.rows(), back.cols(), back.cell_size(), back.origin()),
            (g.rows(), g.cols(), g.cell_size(), g.origin()),
            "{}",
            s.name
        );
        assert_eq!(back.crs(), g.crs(), "{}", s.name);
        let bits = |g: &Grid| g.heights().iter().map(|z| z.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back), bits(&g), "{}", s.name);
        assert!(back.heights()[17].is_nan() && back.heights()[3].is_sign_negative());
        assert_eq!(content_id(&back), id);
        assert!(
            s.store
                .get_terrain(&content_id(&grid(0.4)))
                .unwrap()
                .is_none()
        );
    }
}

#[test]
fn putting_again_is_idempotent_and_another_owner_is_granted() {
    for s in subjects() {
        let g = grid(1.0);
        let (id, _) = put(&s, "alice", &g);
        let again = s.store.put_terrain("alice", &id, &g).unwrap();
        assert_eq!(
            again,
            Put {
                created: false,
                granted: false
            },
            "{}",
            s.name
        );
        let bob = s.store.put_terrain("bob", &id, &g).unwrap();
        assert_eq!(
            bob,
            Put {
                created: false,
                granted: true
            },
            "{}",
            s.name
        );
        assert!(s.store.owns(&id, "alice").unwrap() && s.store.owns(&id, "bob").unwrap());
        assert!(!s.store.owns(&id, "carol").unwrap(), "{}", s.name);
        assert!(!s.store.owns(&content_id(&grid(2.0)), "alice").unwrap());
    }
}

#[test]
fn the_last_owner_takes_the_terrain_and_its_layers_with_it() {
    for s in subjects() {
        let g = grid(1.5);
        let (id, _) = put(&s, "alice", &g);
        put(&s, "bob", &g);
        let st = &s.store;
        st.put_layer(&id, "alice", &layer("rocks", vec![1.0; g.len()]))
            .unwrap();
        st.put_layer(&id, "bob", &layer("dust", vec![2.0; g.len()]))
            .unwrap();
        assert_eq!(
            st.revoke(&id, "carol").unwrap(),
            Revoked::NotOwner,
            "{}",
            s.name
        );
        assert_eq!(
            st.revoke(&id, "alice").unwrap(),
            Revoked::Shared,
            "{}",
            s.name
        );
        assert!(!st.owns(&id, "alice").unwrap());
        // Alice's layers went with her access; bob's stay, and so do the heights.
        assert!(
            st.get_layer(&id, "alice", "rocks").unwrap().is_none(),
            "{}",
            s.name
        );
        assert!(
            st.get_layer(&id, "bob", "dust").unwrap().is_some(),
            "{}",
            s.name
        );
        assert!(st.get_terrain(&id).unwrap().is_some());
        assert_eq!(st.revoke(&id, "alice").unwrap(), Revoked::NotOwner);
        assert_eq!(st.revoke(&id, "bob").unwrap(), Revoked::Last, "{}", s.name);
        assert!(st.get_terrain(&id).unwrap().is_none(), "{}", s.name);
        assert!(!st.owns(&id, "bob").unwrap());
        assert!(st.list_layers(&id, "bob").unwrap().is_empty(), "{}", s.name);
        assert_eq!(st.revoke(&id, "bob").unwrap(), Revoked::NotOwner);
        // Stored again, it is new, with no owner but the uploader's.
        let (_, p) = put(&s, "carol", &g);
        assert!(p.created && p.granted, "{}", s.name);
        assert!(!st.owns(&id, "bob").unwrap(), "{}", s.name);
        assert!(st.get_layer(&id, "bob", "dust").unwrap().is_none());
    }
}

#[test]
fn layers_are_per_owner_and_replaced_listed_and_deleted() {
    for s in subjects() {
        let g = grid(2.5);
        let (id, _) = put(&s, "alice", &g);
        put(&s, "bob", &g);
        let st = &s.store;
        let mut values = vec![0.5f32; g.len()];
        values[4] = f32::NAN;
        values[5] = 1e-30;
        assert!(
            st.put_layer(&id, "alice", &layer("rocks", values.clone()))
                .unwrap()
        );
        assert!(
            st.put_layer(&id, "alice", &layer("dust", vec![1.0; g.len()]))
                .unwrap()
        );
        assert!(!st.layer_exists(&id, "bob", "rocks").unwrap(), "{}", s.name);
        assert!(
            st.get_layer(&id, "bob", "rocks").unwrap().is_none(),
            "{}",
            s.name
        );
        assert_eq!(st.layer_count(&id, "bob").unwrap(), 0);
        let got = st.get_layer(&id, "alice", "rocks").unwrap().expect(s.name);
        assert_eq!(got.info, layer("rocks", values.clone()).info, "{}", s.name);
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&got.values), bits(&values), "{}", s.name);
        // Replacing is not new.
        values[0] = 9.0;
        assert!(
            !st.put_layer(&id, "alice", &layer("rocks", values.clone()))
                .unwrap()
        );
        let got = st.get_layer(&id, "alice", "rocks").unwrap().unwrap();
        assert_eq!(got.values[0], 9.0, "{}", s.name);
        let names: Vec<_> = st
            .list_layers(&id, "alice")
            .unwrap()
            .into_iter()
            .map(|l| l.name)
            .collect();
        assert_eq!(names, ["dust", "rocks"], "{}", s.name);
        assert_eq!(st.layer_count(&id, "alice").unwrap(), 2);
        assert!(st.layer_exists(&id, "alice", "dust").unwrap());
        assert!(st.delete_layer(&id, "alice", "dust").unwrap(), "{}", s.name);
        assert!(!st.layer_exists(&id, "alice", "dust").unwrap());
        assert!(
            !st.delete_layer(&id, "alice", "dust").unwrap(),
            "{}",
            s.name
        );
        assert_eq!(st.layer_count(&id, "alice").unwrap(), 1);
        // A key that does not hold the terrain cannot put a layer on it.
        let err = st
            .put_layer(&id, "carol", &layer("x", vec![0.0; g.len()]))
            .unwrap_err();
        assert!(
            matches!(err, TerrainStoreError::NotOwner { .. }),
            "{}: {err}",
            s.name
        );
        assert!(!st.layer_exists(&id, "carol", "x").unwrap());
    }
}

#[test]
fn damaged_heights_are_reported_not_served() {
    for s in subjects() {
        let Some(damage) = &s.damage else { continue };
        let (id, _) = put(&s, "alice", &grid(3.5));
        damage(&id);
        let err = s.store.get_terrain(&id).unwrap_err();
        assert!(
            matches!(&err, TerrainStoreError::Damaged { why, .. } if why.contains("its content has id")),
            "{}: {err}",
            s.name
        );
        // The owner can still delete it.
        assert_eq!(s.store.revoke(&id, "alice").unwrap(), Revoked::Last);
        assert!(s.store.get_terrain(&id).unwrap().is_none(), "{}", s.name);
    }
}

/// Grants racing each other are all kept; the last two owners revoking at
/// once leave exactly one of them with `Last`, and no terrain without owners.
#[test]
fn concurrent_grants_are_all_kept_and_concurrent_last_revokes_delete_once() {
    for s in subjects() {
        for round in 0..5 {
            let g = grid(10.0 + f64::from(round));
            let id = content_id(&g);
            let owners: Vec<String> = (0..4).map(|i| format!("key-{i}")).collect();
            let puts: Vec<Put> = std::thread::scope(|scope| {
                let handles: Vec<_> = owners
                    .iter()
                    .map(|o| {
                        let (st, g, id) = (&s.store, &g, &id);
                        scope.spawn(move || st.put_terrain(o, id, g).unwrap())
                    })
                    .collect();
                handles.into_iter().map(|h| h.join().unwrap()).collect()
            });
            assert!(puts.iter().all(|p| p.granted), "{}: {puts:?}", s.name);
            // One transaction (or lock) stores the content; files are written
            // before their lock is taken, so racing uploads may each write them.
            let created = puts.iter().filter(|p| p.created).count();
            if s.name == "files" {
                assert!(created >= 1, "{puts:?}");
            } else {
                assert_eq!(created, 1, "{}: {puts:?}", s.name);
            }
            for o in &owners {
                assert!(s.store.owns(&id, o).unwrap(), "{}: {o} lost", s.name);
            }
            assert_eq!(s.store.revoke(&id, &owners[0]).unwrap(), Revoked::Shared);
            assert_eq!(s.store.revoke(&id, &owners[1]).unwrap(), Revoked::Shared);
            let revoked: Vec<Revoked> = std::thread::scope(|scope| {
                let handles: Vec<_> = owners[2..]
                    .iter()
                    .map(|o| {
                        let (st, id) = (&s.store, &id);
                        scope.spawn(move || st.revoke(id, o).unwrap())
                    })
                    .collect();
                handles.into_iter().map(|h| h.join().unwrap()).collect()
            });
            let lasts = revoked.iter().filter(|r| **r == Revoked::Last).count();
            assert_eq!(lasts, 1, "{}: {revoked:?}", s.name);
            assert!(s.store.get_terrain(&id).unwrap().is_none(), "{}", s.name);
        }
    }
}

/// Only the files store has a past to stay compatible with: a restart reads
/// what was written, and a terrain from before owners existed belongs to the
/// anonymous owner.
#[test]
fn files_survive_a_restart_and_old_terrains_belong_to_the_anonymous_owner() {
    let dir = tempfile::tempdir().unwrap();
    let open = || FilesTerrainStore::new(dir.path().join("terrains"), dir.path().join("layers"));
    let g = grid(4.0);
    let id = content_id(&g);
    {
        let st = open();
        st.put_terrain("alice", &id, &g).unwrap();
        st.put_layer(&id, "alice", &layer("rocks", vec![3.0; g.len()]))
            .unwrap();
    }
    let st = open();
    assert!(st.owns(&id, "alice").unwrap() && !st.owns(&id, "anonymous").unwrap());
    assert_eq!(
        st.get_layer(&id, "alice", "rocks").unwrap().unwrap().values[7],
        3.0
    );
    assert_eq!(
        st.put_terrain("alice", &id, &g).unwrap(),
        Put {
            created: false,
            granted: false
        }
    );
    // Without its owners file (as every release before owners wrote it).
    std::fs::remove_file(dir.path().join("terrains").join(format!("{id}.owners"))).unwrap();
    let st = open();
    assert!(st.owns(&id, "anonymous").unwrap());
    assert!(!st.owns(&id, "alice").unwrap());
    assert!(st.get_terrain(&id).unwrap().is_some());
}
