//! The LRF behind a trait, and the conversion of its scans to the snake crate's type.

use std::time::Duration;

use crate::lrf::{DecodeError, Driver, DriverError, Scan, Transport};

/// A laser range finder streaming scans (`MD`), polled once per sample.
pub trait RangeFinder {
    /// Reads what has arrived without waiting longer than a millisecond or so; `Ok(true)`
    /// if `scan` now holds a newer scan than before.
    fn poll_latest(&mut self, scan: &mut Scan) -> Result<bool, DriverError>;

    /// Undecodable replies so far and the last such error.
    fn decode_errors(&self) -> (u64, Option<DecodeError>);
}

/// How long one poll waits for bytes: long enough to finish a scan already in flight
/// on a pty, short against any sample period.
const POLL_SLICE: Duration = Duration::from_millis(1);

impl<T: Transport> RangeFinder for Driver<T> {
    fn poll_latest(&mut self, scan: &mut Scan) -> Result<bool, DriverError> {
        let mut newer = false;
        // Bounded: a stream that never pauses still ends the poll (scans come every
        // 100 ms on the sensor, far slower than we drain).
        for _ in 0..64 {
            match self.next_scan(scan, POLL_SLICE) {
                Ok(()) => newer = true,
                Err(DriverError::Timeout { .. }) => break,
                Err(e) => return Err(e),
            }
        }
        Ok(newer)
    }

    fn decode_errors(&self) -> (u64, Option<DecodeError>) {
        Driver::decode_errors(self)
    }
}

/// Converts an LRF scan into the snake crate's scan, reusing `out`'s buffer.
/// Invalid readings (error codes, out of range) become NaN ("no return").
/// Bearings: step numbers grow counter-clockwise, which is +z_s for the head's LRF
/// mounted with its scan plane vertical (the side view the estimator works in).
pub fn to_snake_scan(scan: &Scan, out: &mut snake::sensors::Scan) {
    out.ranges_m.clear();
    out.ranges_m.extend((0..scan.len()).map(|i| scan.range_m(i).unwrap_or(f64::NAN)));
    out.angle_min_rad = scan.angle(0);
    out.angle_step_rad = scan.angle_increment();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lrf::SensorGeometry;

    #[test]
    fn conversion_keeps_bearings_and_marks_invalid() {
        let g = SensorGeometry::URG_04LX;
        let s = Scan::from_raw(g, 44, 1, 0, &[1000, 5, 6000, 20]);
        let mut out = snake::sensors::Scan::with_capacity(4);
        to_snake_scan(&s, &mut out);
        assert_eq!(out.ranges_m.len(), 4);
        assert_eq!(out.ranges_m[0], 1.0);
        assert!(out.ranges_m[1].is_nan() && out.ranges_m[2].is_nan());
        assert_eq!(out.ranges_m[3], 0.02);
        let p = snake::sensors::LrfParams::urg_04lx();
        assert!((out.angle_min_rad - p.angle_min_rad).abs() < 1e-12);
        assert!((out.angle_step_rad - p.angle_step_rad).abs() < 1e-15);
        assert!((out.angle(3) - s.angle(3)).abs() < 1e-12);
    }
}
