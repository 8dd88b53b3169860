//! PostgreSQL for tests: the server `ROVER_PLANNER_PG_URL` names (by default
//! this machine's, `postgres://postgres@127.0.0.1:5432/test`), and a database of
//! its own per test (`rp_test_<uuid>`), dropped afterwards. As with the GIS checks,
//! a plain `cargo test` on a machine without PostgreSQL skips these tests and says
//! so; with `ROVER_PLANNER_PG_TESTS=1` (as `.ci/run` sets it) or an explicit URL a
//! server that cannot be reached fails them instead.
#![allow(dead_code)]

const DEFAULT_URL: &str = "postgres://postgres@127.0.0.1:5432/test";

/// The URL of the database through which test databases are made, or `None`
/// when no server answers and none was asked for.
pub fn admin_url() -> Option<String> {
    let given = std::env::var("ROVER_PLANNER_PG_URL").ok();
    let required = given.is_some() || std::env::var("ROVER_PLANNER_PG_TESTS").as_deref() == Ok("1");
    let url = given.unwrap_or_else(|| DEFAULT_URL.to_string());
    match reachable(&url) {
        Ok(()) => Some(url),
        Err(e) if required => panic!("PostgreSQL at {url} cannot be reached: {e}"),
        Err(e) => {
            // Past the test harness's capture (eprintln! is shown only on failure),
            // so that a passing run still says what it left out.
            use std::io::Write;
            let _ = writeln!(
                std::io::stderr(),
                "no PostgreSQL at {url} ({e}): this PostgreSQL test is skipped; \
                 set ROVER_PLANNER_PG_URL, or ROVER_PLANNER_PG_TESTS=1 to make it required"
            );
            None
        }
    }
}

/// Runs `f`'s future to completion on a current-thread runtime on a thread of its
/// own, so that sync and async tests alike may call these helpers.
fn on_own_runtime<T: Send + 'static, F: std::future::Future<Output = T> + 'static>(
    f: impl FnOnce() -> F + Send + 'static,
) -> T {
    std::thread::spawn(move || {
        tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .unwrap()
            .block_on(f())
    })
    .join()
    .expect("the helper's thread ran")
}

/// Whether a connection to `url` opens within a few seconds.
fn reachable(url: &str) -> Result<(), String> {
    let url = url.to_string();
    on_own_runtime(move || async move {
        let connect = tokio_postgres::connect(&url, tokio_postgres::NoTls);
        match tokio::time::timeout(std::time::Duration::from_secs(5), connect).await {
            Ok(Ok((client, conn))) => {
                drop(client);
                let _ = conn.await;
                Ok(())
            }
            Ok(Err(e)) => Err(e.to_string()),
            Err(_) => Err("no answer in 5 s".to_string()),
        }
    })
}

/// Runs statements on a database (CREATE / DROP DATABASE on the admin one), on a
/// thread of its own so that async tests may call it too.
pub fn admin(url: &str, sql: &str) {
    let (url, sql) = (url.to_string(), sql.to_string());
    on_own_runtime(move || async move {
        let (client, conn) = tokio_postgres::connect(&url, tokio_postgres::NoTls)
            .await
            .unwrap_or_else(|e| panic!("cannot reach {url}: {e}"));
        let driver = tokio::spawn(conn);
        client.batch_execute(&sql).await.unwrap();
        drop(client);
        let _ = driver.await;
    })
}

/// The rows a query on `url` returns, as text columns.
pub fn query(url: &str, sql: &str) -> Vec<Vec<Option<String>>> {
    let (url, sql) = (url.to_string(), sql.to_string());
    on_own_runtime(move || async move {
        let (client, conn) = tokio_postgres::connect(&url, tokio_postgres::NoTls)
            .await
            .unwrap();
        let driver = tokio::spawn(conn);
        let mut out = Vec::new();
        for m in client.simple_query(&sql).await.unwrap() {
            if let tokio_postgres::SimpleQueryMessage::Row(r) = m {
                out.push((0..r.len()).map(|i| r.get(i).map(str::to_string)).collect());
            }
        }
        drop(client);
        let _ = driver.await;
        out
    })
}

/// A database of its own, dropped (connections and all) with this.
pub struct TestDb {
    admin: String,
    pub name: String,
    pub url: String,
}

impl TestDb {
    pub fn new(admin_url: &str) -> Self {
        let name = format!("rp_test_{}", uuid::Uuid::new_v4().simple());
        admin(admin_url, &format!("CREATE DATABASE {name}"));
        // The same server and user, the new database.
        let url = replace_db(admin_url, &name);
        Self {
            admin: admin_url.to_string(),
            name,
            url,
        }
    }
}

/// `admin_url` with its database name replaced by `name`.
fn replace_db(admin_url: &str, name: &str) -> String {
    let (base, query) = admin_url.split_once('?').unwrap_or((admin_url, ""));
    let slash = base.rfind('/').unwrap();
    let base = if base[..slash].ends_with('/') {
        format!("{base}/{name}")
    } else {
        format!("{}/{name}", &base[..slash])
    };
    if query.is_empty() {
        base
    } else {
        format!("{base}?{query}")
    }
}

impl Drop for TestDb {
    fn drop(&mut self) {
        admin(
            &self.admin,
            &format!("DROP DATABASE IF EXISTS {} WITH (FORCE)", self.name),
        );
    }
}

#[test]
fn test_database_urls_keep_server_and_options() {
    assert_eq!(
        replace_db("postgres://postgres@127.0.0.1:5432/test", "x"),
        "postgres://postgres@127.0.0.1:5432/x"
    );
    assert_eq!(
        replace_db("postgres://u:p@h/test?sslmode=disable", "x"),
        "postgres://u:p@h/x?sslmode=disable"
    );
}
