//! The command line: `serve`, `migrate`, `plan`, `terrain`, `openapi`. One file per command;
//! the options and helpers they share in [`common`].

mod common;
mod migrate;
mod plan;
mod serve;
mod terrain;

use crate::api::openapi_json;
use clap::{Parser, Subcommand};
use migrate::{MigrateArgs, migrate};
use plan::{PlanArgs, plan};
use serve::{ServeArgs, serve};
use std::process::ExitCode;
use terrain::{TerrainCommand, terrain};

#[derive(Parser)]
#[command(
    name = "rover-planner",
    version,
    about = "Terrain-aware path planning for wheeled rovers"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the HTTP service.
    Serve(ServeArgs),
    /// Apply the PostgreSQL store's missing migrations, then exit.
    Migrate(MigrateArgs),
    /// Run one job request without a server and print its result JSON.
    Plan(PlanArgs),
    /// Inspect or render a terrain file offline.
    #[command(subcommand)]
    Terrain(TerrainCommand),
    /// Print the OpenAPI document.
    Openapi,
}

/// Entry point of the binary.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Serve(args) => serve(args),
        Command::Migrate(args) => migrate(args),
        Command::Plan(args) => plan(args),
        Command::Terrain(cmd) => terrain(cmd),
        Command::Openapi => {
            print!("{}", openapi_json());
            ExitCode::SUCCESS
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Clap checks argument names only when a command is parsed; this checks them all.
    #[test]
    fn the_command_line_is_well_formed() {
        use clap::CommandFactory;
        Cli::command().debug_assert();
    }
}
