//! Write the initial plans of Example 1 and the experiment as MPS:
//! `cargo run --release -p mpc --example export_initial [DIR]` (default /tmp/mpc_instances).

use mpc::{Formulation, Params};
use solver::mps::{write_file, Format};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args().nth(1).unwrap_or_else(|| "/tmp/mpc_instances".into());
    std::fs::create_dir_all(&dir)?;
    for (name, p) in [("example1", Params::example1()), ("experiment", Params::experiment())] {
        for transition in [false, true] {
            let mut p = p.clone();
            p.transition = transition;
            let f = Formulation::new(&p)?;
            let pr = &f.problem;
            let file = format!("{dir}/{name}{}.mps", if transition { "_transition" } else { "" });
            write_file(std::path::Path::new(&file), &f.mps_model(name), Format::Free)?;
            println!("{file}: {} columns ({} binaries), {} rows, {} nonzeros in A", pr.n(), pr.num_integers(), pr.m(), pr.a.val().len());
        }
    }
    Ok(())
}
