fn main() {
    let raw: Vec<String> = std::env::args().skip(1).collect(); let a: Vec<f64> = raw.iter().map(|s| s.parse().unwrap()).collect();
    let mut sc = snake::sim::Scenario::experiment();
    sc.world = snake::world::World::single_step(a[1], a[0]).unwrap();
    sc.slip = a[2];
    sc.seed = raw[3].parse().unwrap();
    let (s, log) = if a.get(4) == Some(&1.0) { snake::sim::run(&sc, snake::climb::MpcPlanner::experiment().unwrap()).unwrap() } else { snake::sim::run(&sc, snake::climb::RulePlanner::experiment()).unwrap() };
    let step = a.get(5).copied().unwrap_or(5.0) as usize;
    for r in log.records.iter().step_by(step) {
        println!("t={:6.1} st={} mode={} true=({:.3},{:.3}) int=({:.3},{:.3},{:.3},{:.3}) m={} {} {:.4}s f={} b={} est={:?} pen={:.4}", r.t, r.state, r.mode, r.head_true[0], r.head_true[1], r.head_int.x, r.head_int.z, r.head_int.vx, r.head_int.vz, r.m, r.plan.as_str(), r.solve_time_s, r.found as u8, r.both_planes as u8, r.estimate.map(|e| (e.x_s, e.z_s, e.z_err)), r.penetration);
    }
    println!("{:?} {:?} {:?} {} {}", s.success, s.head_landed_s, s.body_up_s, s.collisions, s.end);
}
