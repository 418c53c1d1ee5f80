//! `stepclimb`: the command line of the step-climbing toolkit.
//!
//! * `stepclimb solve FILE` solves an MPS/QPS file with our solver.
//! * `stepclimb simulate` (also the default with no arguments: the paper's experiment)
//!   runs the closed-loop climb in simulation and writes a report folder.
//! * `stepclimb check` solves every
//!   problem of the shared QP data sets and compares with the reference objectives.
//! * `stepclimb plan --scenario example1|experiment [--transition] [--json] [--svg F]
//!   [--closed-loop] [--export-mps DIR]` runs the head-trajectory MIQP planner.
//! * `stepclimb run --bus socketcan:IFACE|slcan:PATH --lrf PATH [--config FILE]` runs
//!   Algorithm 1 on the robot.
//! * `stepclimb virtual-robot --bus slcan:PATH --lrf PATH` serves the simulated robot.

mod check;
mod plan;
mod run;
mod simulate;
mod solve;
mod virtual_robot;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "stepclimb", version, about = "Step climbing for a snake robot: solver, planner, simulation, robot loop")]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Solve an MPS/QPS file (free or fixed format) with our QP solver.
    Solve(solve::SolveArgs),
    /// Solve the shared QP test sets and compare with their reference objectives.
    Check(check::CheckArgs),
    /// Plan the head trajectory with the MIQP (one plan, or --closed-loop).
    Plan(plan::PlanArgs),
    /// Simulate the closed-loop climb (one run with a report folder, or --monte-carlo K).
    Simulate(simulate::SimulateArgs),
    /// Run Algorithm 1 on the robot (or the virtual robot) over CAN and the LRF.
    Run(run::RunArgs),
    /// Serve the simulated robot on SLCAN and SCIP 2.0 pseudo-terminals.
    VirtualRobot(virtual_robot::VirtualRobotArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Solve(a)) => solve::run(&a),
        Some(Command::Check(a)) => check::run(&a),
        Some(Command::Plan(a)) => plan::run(&a),
        Some(Command::Simulate(a)) => simulate::run(&a),
        Some(Command::Run(a)) => run::run(&a),
        Some(Command::VirtualRobot(a)) => virtual_robot::run(&a),
        // The paper's experiment in simulation, with a report folder.
        None => simulate::run(&simulate::SimulateArgs::default()),
    };
    match result {
        Ok(code) => code,
        Err(msg) => {
            eprintln!("stepclimb: {msg}");
            ExitCode::from(2)
        }
    }
}
