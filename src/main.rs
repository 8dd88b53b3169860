fn main() -> std::process::ExitCode {
    rover_planner::cli::main()
}
