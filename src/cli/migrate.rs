//! `rover-planner migrate`: applies the PostgreSQL store's migrations alone (what
//! `serve --database-url` also does at start), e.g. as a deploy step before the
//! replicas roll.

use crate::jobs::store::postgres::PgStore;
use clap::Args;
use std::process::ExitCode;

#[derive(Args)]
pub struct MigrateArgs {
    /// PostgreSQL URL (`postgres://user[:password]@host[:port]/db`).
    #[arg(long, env = "ROVER_PLANNER_DATABASE_URL", hide_env_values = true)]
    database_url: String,
}

pub fn migrate(args: MigrateArgs) -> ExitCode {
    match PgStore::migrate_url(&args.database_url) {
        Ok(applied) if applied.is_empty() => {
            println!("the schema is current");
            ExitCode::SUCCESS
        }
        Ok(applied) => {
            let list: Vec<String> = applied.iter().map(i64::to_string).collect();
            println!("applied migrations {}", list.join(", "));
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("cannot migrate the database: {e}");
            ExitCode::from(1)
        }
    }
}
