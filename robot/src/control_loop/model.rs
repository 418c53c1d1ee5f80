//! The PC's internal model of the body: what the goals it sent make the robot do.
//!
//! Odometry integrates the commanded head velocity (the wheels are passive, nothing
//! measures travel); the shape is a `snake::model::Body` driven by the tracking
//! controller's commands, exactly as the simulation's internal model, and the goal
//! set is that shape's pitch angles plus the lateral wave on the yaw joints. Landing
//! is taken from telemetry (head contact with the head above the rear plane), with
//! the measured height.

use snake::climb::{Decision, HeadState};
use snake::control::{track, yaw_reference, Gains};
use snake::model::{pitch_angles, Body, RobotParams};
use snake::sensors::Odometry;

use super::joints::{to_wire, PITCH, YAW};
use crate::module_protocol::JOINT_COUNT;

/// The commanded body.
#[derive(Debug, Clone)]
pub struct CommandModel {
    params: RobotParams,
    gains: Gains,
    substeps: usize,
    body: Body,
    odo: Odometry,
    head_vel: [f64; 2],
    gait_s: f64,
    joints: Vec<[f64; 2]>,
    phi: Vec<f64>,
    psi: Vec<f64>,
}

impl CommandModel {
    /// The robot lying flat, head tip at odometry x `x_head0`. Needs the paper's
    /// 8 modules (the wire carries 15 joints).
    pub fn new(params: RobotParams, gains: Gains, substeps: usize, x_head0: f64) -> Option<Self> {
        if params.modules != YAW {
            return None;
        }
        let n = params.modules;
        let body = Body::flat(&params, x_head0, 0.0);
        Some(CommandModel {
            params,
            gains,
            substeps: substeps.max(1),
            body,
            odo: Odometry { x: x_head0, z: 0.0, travelled: 0.0 },
            head_vel: [0.0; 2],
            gait_s: 0.0,
            joints: vec![[0.0; 2]; n + 1],
            phi: vec![0.0; n],
            psi: vec![0.0; n - 1],
        })
    }

    /// Robot geometry.
    pub fn params(&self) -> &RobotParams {
        &self.params
    }

    /// Whether the model has the head on the front plane.
    pub fn head_landed(&self) -> bool {
        self.body.head_landed()
    }

    /// Internal head height above the rear plane.
    fn z(&self) -> f64 {
        if self.body.head_landed() {
            self.body.z_front - self.body.z_rear
        } else {
            2.0 * self.params.module_length() * self.body.a2.sin()
        }
    }

    /// The head state Algorithm 1 works with.
    pub fn head_state(&self) -> HeadState {
        HeadState { x: self.odo.x, z: self.z(), vx: self.head_vel[0], vz: self.head_vel[1] }
    }

    /// Odometry's travel, m.
    pub fn travelled(&self) -> f64 {
        self.odo.travelled
    }

    /// The head touched the front plane `height` above the rear one; the corner is
    /// believed at odometry x `corner_x`.
    pub fn land(&mut self, height: f64, corner_x: f64) {
        let z_front = self.body.z_rear + height;
        self.body.land(&self.params, z_front, corner_x);
        self.head_vel[1] = 0.0;
    }

    /// Tracks the decision's reference over one period of `delta` s (model time).
    pub fn advance(&mut self, d: &Decision, delta: f64) {
        let p = &self.params;
        let l = p.module_length();
        let dt = delta / self.substeps as f64;
        for s in 0..self.substeps {
            let r = d.reference(s as f64 * dt);
            let raised = !self.body.head_landed();
            let zh = if raised { 2.0 * l * self.body.a2.sin() } else { self.body.z_front - self.body.z_rear };
            let cmd = track(p, self.gains, raised, self.body.a2, [self.odo.x, zh], r);
            self.body.advance(p, cmd.v, cmd.pitch_rate, dt);
            self.odo.integrate(cmd.head_vx, zh, dt);
            self.gait_s += cmd.v * dt;
            self.head_vel = [cmd.head_vx, cmd.head_vz];
        }
    }

    /// The goal set for the current shape, wire order (rad).
    pub fn goals(&mut self) -> [f64; JOINT_COUNT] {
        self.body.joints(&self.params, &mut self.joints);
        pitch_angles(&self.joints, &mut self.psi);
        yaw_reference(&self.params, self.gait_s, self.body.head_landed(), &mut self.phi);
        let mut phi = [0.0; YAW];
        let mut psi = [0.0; PITCH];
        phi.iter_mut().zip(&self.phi).for_each(|(o, v)| *o = *v);
        psi.iter_mut().zip(&self.psi).for_each(|(o, v)| *o = *v);
        to_wire(&phi, &psi)
    }
}
