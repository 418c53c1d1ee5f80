//! The simulated robot behind the wires: the snake crate's world, body and sensors,
//! stepped once per applied goal set.
//!
//! The snake crate's simulation runs its own closed loop, so this adapter drives its
//! pieces (`model::Body`, `world::World`, `sensors`) from joint goals instead:
//! * propulsion comes from the lateral wave — the travel is the phase advance of the
//!   yaw goals (φ4, φ5 carry the wave in every mode) divided by its wave number, and
//!   slips by `slip`;
//! * before landing the connecting part follows the pitch goals (α = (ψ3 − ψ1)/2),
//!   rate-limited like the servos;
//! * the head cannot go through a surface: touching a higher plane lands it, after
//!   which the body's shape follows the corner (the pitch servos are compliant there
//!   in this model) and only propulsion moves it.

use snake::model::{pitch_angles, Body, Mode, RobotParams};
use snake::rng::Rng;
use snake::sensors::{simulate_scan, Contacts, LrfParams, LrfPose, Scan};
use snake::world::World;
use snake::SnakeError;

use crate::control_loop::joints::{from_wire, to_wire, PITCH, YAW};
use crate::module_protocol::JOINT_COUNT;

/// Everything that defines the simulated robot and its world.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldConfig {
    /// The terrain (one step).
    pub world: World,
    /// Robot geometry (8 modules).
    pub robot: RobotParams,
    /// LRF model.
    pub lrf: LrfParams,
    /// Odometry travel / true travel (≥ 1).
    pub slip: f64,
    /// LRF pitch while the head is raised, rad.
    pub droop: f64,
    /// Noise seed.
    pub seed: u64,
    /// Integration sub-steps per goal set.
    pub substeps: usize,
}

impl WorldConfig {
    /// The world of a snake scenario.
    pub fn from_scenario(sc: &snake::sim::Scenario) -> Self {
        WorldConfig {
            world: sc.world.clone(),
            robot: sc.robot.clone(),
            lrf: sc.lrf.clone(),
            slip: sc.slip,
            droop: sc.droop,
            seed: sc.seed,
            substeps: sc.substeps,
        }
    }
}

/// What the sensors read now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Present {
    /// Joint angles, wire order, rad.
    pub positions: [f64; JOINT_COUNT],
    /// Wheel contact per module, head first.
    pub wheels: [bool; YAW],
    /// Head contact sensor.
    pub head: bool,
}

/// The simulated robot in its world.
#[derive(Debug, Clone)]
pub struct VirtualWorld {
    cfg: WorldConfig,
    body: Body,
    rng: Rng,
    joints: Vec<[f64; 2]>,
    psi: Vec<f64>,
    yaw: [f64; YAW],
    /// Wave phase of the last goal set, rad.
    phase: Option<f64>,
    contacts: Contacts,
    scan: Scan,
    max_penetration: f64,
    steps: u64,
}

impl VirtualWorld {
    /// The robot flat on the rear plane, head tip at x = 0.
    pub fn new(cfg: WorldConfig) -> Result<Self, SnakeError> {
        cfg.robot.validate()?;
        if cfg.robot.modules != YAW {
            return Err(SnakeError::InvalidParams("the wire protocol carries exactly 8 modules".into()));
        }
        if cfg.world.edge_count() != 1 {
            return Err(SnakeError::InvalidScenario("the virtual robot models one step".into()));
        }
        let n = cfg.robot.modules;
        let body = Body::flat(&cfg.robot, 0.0, cfg.world.height(0.0));
        Ok(VirtualWorld {
            rng: Rng::new(cfg.seed),
            joints: vec![[0.0; 2]; n + 1],
            psi: vec![0.0; n - 1],
            yaw: [0.0; YAW],
            phase: None,
            contacts: Contacts::new(n),
            scan: Scan::with_capacity(cfg.lrf.beams),
            max_penetration: 0.0,
            steps: 0,
            body,
            cfg,
        })
    }

    /// The body.
    pub fn body(&self) -> &Body {
        &self.body
    }

    /// True head tip, m.
    pub fn head(&self) -> [f64; 2] {
        self.body.head(&self.cfg.robot)
    }

    /// Deepest the body has been inside the solid, m (0 = never collided).
    pub fn max_penetration(&self) -> f64 {
        self.max_penetration
    }

    /// Goal sets applied.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The world's configuration.
    pub fn config(&self) -> &WorldConfig {
        &self.cfg
    }

    /// Whether every module is on the front plane.
    pub fn body_up(&self) -> bool {
        self.body.is_up()
    }

    /// Reads the joint angles and contact sensors.
    pub fn present(&mut self) -> Present {
        let p = &self.cfg.robot;
        self.body.joints(p, &mut self.joints);
        pitch_angles(&self.joints, &mut self.psi);
        self.contacts.read(&self.cfg.world, p, &self.joints);
        let mut psi = [0.0; PITCH];
        psi.iter_mut().zip(&self.psi).for_each(|(o, v)| *o = *v);
        let mut wheels = [false; YAW];
        wheels.iter_mut().zip(&self.contacts.wheels).for_each(|(o, v)| *o = *v);
        Present { positions: to_wire(&self.yaw, &psi), wheels, head: self.contacts.head }
    }

    /// Phase θ of φ4 = A sin θ, with φ5 = A sin(θ − k l).
    fn wave_phase(&self, phi: &[f64; YAW]) -> Option<f64> {
        let p = &self.cfg.robot;
        let a = p.wave_amplitude;
        let kl = core::f64::consts::TAU / p.wave_length * p.module_length();
        if a < 1e-6 || kl.sin().abs() < 1e-3 {
            return None;
        }
        let (s4, s5) = (phi.get(3)? / a, phi.get(4)? / a);
        let c4 = (s4 * kl.cos() - s5) / kl.sin();
        Some(s4.atan2(c4))
    }

    /// Moves the robot to the goal set over `move_time_s` seconds.
    pub fn apply(&mut self, goals: &[f64; JOINT_COUNT], move_time_s: f64) {
        let (phi, psi) = from_wire(goals);
        let p = self.cfg.robot.clone();
        let k = core::f64::consts::TAU / p.wave_length;
        let travel = match (self.phase, self.wave_phase(&phi)) {
            (Some(old), Some(new)) => {
                let d = (new - old + core::f64::consts::PI).rem_euclid(core::f64::consts::TAU) - core::f64::consts::PI;
                d / k
            }
            _ => 0.0,
        };
        self.phase = self.wave_phase(&phi).or(self.phase);
        self.yaw = phi;
        let t = move_time_s.max(1e-6);
        let v = travel / t / self.cfg.slip;
        let alpha_goal = 0.5 * (psi[2] - psi[0]);
        let w = ((alpha_goal - self.body.a2) / t).clamp(-p.max_pitch_rate, p.max_pitch_rate);
        let n = self.cfg.substeps.max(1);
        let dt = t / n as f64;
        for _ in 0..n {
            self.body.advance(&p, v, w, dt);
            if matches!(self.body.mode, Mode::Raised) {
                let h = self.body.head(&p);
                let surf = self.cfg.world.height(h[0]);
                if h[1] <= surf + 1e-9 {
                    if surf > self.body.z_rear + 1e-6 {
                        let e = self.cfg.world.edge(0).map_or(h[0], |e| e.x);
                        self.body.land(&p, surf, e);
                    } else if self.body.a2 < 0.0 {
                        self.body.a2 = 0.0;
                        self.body.a3 = 0.0;
                    }
                }
            }
            self.body.joints(&p, &mut self.joints);
            for win in self.joints.windows(2) {
                for q in 0..=8 {
                    let f = f64::from(q) / 8.0;
                    let (x, z) = (win[0][0] + f * (win[1][0] - win[0][0]), win[0][1] + f * (win[1][1] - win[0][1]));
                    self.max_penetration = self.max_penetration.max(self.cfg.world.penetration(x, z));
                }
            }
        }
        self.steps += 1;
    }

    /// Renders an LRF scan at the head's pose into per-step ranges in mm (the
    /// URG-04LX's steps; 0 = no return, an error code below the 20 mm minimum).
    pub fn render_lrf(&mut self, first_step: usize, ranges_by_step: &mut Vec<u32>, steps: usize) {
        let p = &self.cfg.robot;
        let head = self.body.head(p);
        let raised = matches!(self.body.mode, Mode::Raised) && self.body.a2 > 1e-6;
        let pitch = if raised { self.cfg.droop } else { 0.0 };
        let pose = LrfPose { x: head[0] - p.lrf_height * pitch.sin(), z: head[1] + p.lrf_height * pitch.cos(), pitch };
        simulate_scan(&self.cfg.world, pose, &self.cfg.lrf, &mut self.rng, &mut self.scan);
        ranges_by_step.clear();
        ranges_by_step.resize(steps, 0);
        for (i, r) in self.scan.ranges_m.iter().enumerate() {
            if let Some(slot) = ranges_by_step.get_mut(first_step + i) {
                *slot = if r.is_finite() { (r * 1000.0).round().clamp(0.0, 262_143.0) as u32 } else { 0 };
            }
        }
    }
}
