//! Closed loop on the ideal double integrator, one line per sample:
//! `cargo run --release -p mpc --example closed_loop [example1|experiment] [transition]`.

use mpc::{sim, Params};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let mut p = match args.get(1).map(String::as_str) {
        Some("experiment") => Params::experiment(),
        _ => Params::example1(),
    };
    p.transition = args.iter().any(|a| a == "transition");
    let run = sim::closed_loop(&p, 10.0, 400, |_, _| {})?;
    for s in &run.samples {
        println!(
            "{:3} t={:6.2} x={:.4} z={:.4} vx={:+.4} vz={:+.4} m={:2} obs={} {:>16} obj={:.6} {:7.2} ms nodes={}",
            s.k, s.t, s.state.x, s.state.z, s.state.vx, s.state.vz, s.m, s.observed as u8, s.status.as_str(), s.objective,
            1e3 * s.solve_time_s, s.nodes
        );
    }
    println!("landed={} final={:?}", run.landed, run.final_state);
    Ok(())
}
