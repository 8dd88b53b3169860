//! PostgreSQL for tests: the server `ROVER_PLANNER_PG_URL` names, and a database
//! of its own per test (`rp_test_<uuid>`), dropped afterwards. Without the URL a
//! test fails, unless `ROVER_PLANNER_PG_TESTS=skip` opts out in so many words.
#![allow(dead_code)]

/// The URL of the database through which test databases are made, or `None`
/// when this run opted out of PostgreSQL in so many words.
pub fn admin_url() -> Option<String> {
    if let Ok(url) = std::env::var("ROVER_PLANNER_PG_URL") {
        return Some(url);
    }
    if std::env::var("ROVER_PLANNER_PG_TESTS").as_deref() == Ok("skip") {
        eprintln!("ROVER_PLANNER_PG_TESTS=skip: the PostgreSQL half of the suite is skipped");
        return None;
    }
    panic!(
        "ROVER_PLANNER_PG_URL is not set: give it (e.g. postgres://postgres@127.0.0.1:5432/test) \
         or set ROVER_PLANNER_PG_TESTS=skip to run without PostgreSQL"
    );
}

/// Runs statements on a database (CREATE / DROP DATABASE on the admin one), on a
/// thread of its own so that async tests may call it too.
pub fn admin(url: &str, sql: &str) {
    let (url, sql) = (url.to_string(), sql.to_string());
    std::thread::spawn(move || {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .unwrap();
        rt.block_on(async {
            let (client, conn) = tokio_postgres::connect(&url, tokio_postgres::NoTls)
                .await
                .unwrap_or_else(|e| panic!("cannot reach {url}: {e}"));
            let driver = tokio::spawn(conn);
            client.batch_execute(&sql).await.unwrap();
            drop(client);
            let _ = driver.await;
        });
    })
    .join()
    .expect("the statement ran");
}

/// The rows a query on `url` returns, as text columns.
pub fn query(url: &str, sql: &str) -> Vec<Vec<Option<String>>> {
    let (url, sql) = (url.to_string(), sql.to_string());
    std::thread::spawn(move || {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .unwrap();
        rt.block_on(async {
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
    })
    .join()
    .unwrap()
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
