//! The device side: a virtual URG-04LX that answers command lines with the
//! exact bytes the real sensor sends, so the driver can be exercised over an
//! in-memory pipe or a pseudo-terminal.

use crate::lrf::checksum::checksum;
use crate::lrf::encoding::{encode, Width};
use crate::lrf::protocol::{
    encode_command, parse_command, Command, CommandError, CommandKind, ScanRequest, SensorParameters, VersionInfo,
    MAX_COMMAND_LEN,
};
use crate::lrf::protocol::decoder::DATA_BLOCK_LEN;
use crate::lrf::transport::{deadline_after, Transport};
use std::io;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Appends `payload`, its check character and LF.
fn push_checked_line(payload: &[u8], out: &mut Vec<u8>) {
    out.extend_from_slice(payload);
    out.push(checksum(payload));
    out.push(b'\n');
}

/// A status-only reply: echo, status with check character, empty line.
pub fn encode_status_reply(echo: &[u8], status: [u8; 2], out: &mut Vec<u8>) {
    out.extend_from_slice(echo);
    out.push(b'\n');
    push_checked_line(&status, out);
    out.push(b'\n');
}

/// A `VV`/`PP`/`II` reply with status `00`; each field's check character
/// covers `KEY:VALUE` without the `;`, as the specification's examples do.
pub fn encode_info_reply(echo: &[u8], fields: &[(&str, &str)], out: &mut Vec<u8>) {
    out.extend_from_slice(echo);
    out.push(b'\n');
    push_checked_line(b"00", out);
    for (key, value) in fields {
        let start = out.len();
        out.extend_from_slice(key.as_bytes());
        out.push(b':');
        out.extend_from_slice(value.as_bytes());
        let sum = checksum(out.get(start..).unwrap_or_default());
        out.push(b';');
        out.push(sum);
        out.push(b'\n');
    }
    out.push(b'\n');
}

/// A scan reply: echo, `status`, 4-character time stamp, then the values in
/// `width` characters, cut into lines of 64 characters each with its check
/// character (values run on across lines), and the empty line.
///
/// Values above the width's maximum are clipped to it.
pub fn encode_scan_reply(
    echo: &[u8],
    status: [u8; 2],
    timestamp: u32,
    values: impl IntoIterator<Item = u32>,
    width: Width,
    out: &mut Vec<u8>,
) {
    out.extend_from_slice(echo);
    out.push(b'\n');
    push_checked_line(&status, out);
    let mut ts = [0u8; 4];
    // Masked to 24 bits, which always fits four characters.
    let _ = encode(timestamp & 0x00FF_FFFF, Width::Four, &mut ts);
    push_checked_line(&ts, out);
    let mut block = [0u8; DATA_BLOCK_LEN];
    let mut fill = 0usize;
    let mut chars = [0u8; 3];
    for v in values {
        let n = encode(v.min(width.max_value()), width, &mut chars).unwrap_or(0);
        for &c in chars.get(..n).unwrap_or_default() {
            if let Some(slot) = block.get_mut(fill) {
                *slot = c;
                fill += 1;
            }
            if fill == DATA_BLOCK_LEN {
                push_checked_line(&block, out);
                fill = 0;
            }
        }
    }
    if fill > 0 {
        push_checked_line(block.get(..fill).unwrap_or_default(), out);
    }
    out.push(b'\n');
}

/// Merges `cluster` adjacent steps the way the sensor does: the smallest
/// value that is not an error code (below `min_valid`), else the first value.
fn cluster_value(steps: &[u32], min_valid: u32) -> u32 {
    steps
        .iter()
        .copied()
        .filter(|&v| v >= min_valid)
        .min()
        .or_else(|| steps.first().copied())
        .unwrap_or(0)
}

/// The values a scan request yields from per-step ranges (index = step;
/// missing steps read as error code 0).
pub fn scan_values<'a>(request: &ScanRequest, ranges_by_step: &'a [u32], min_valid: u32) -> impl Iterator<Item = u32> + 'a {
    let start = usize::from(request.start_step);
    let end = usize::from(request.end_step);
    let c = usize::from(request.cluster_size());
    (start..=end).step_by(c).map(move |first| {
        let last = (first + c - 1).min(end);
        match ranges_by_step.get(first..=last.min(ranges_by_step.len().saturating_sub(1))) {
            Some(steps) if first < ranges_by_step.len() => cluster_value(steps, min_valid),
            _ => 0,
        }
    })
}

#[derive(Debug, Clone)]
struct Stream {
    request: ScanRequest,
    tag: Vec<u8>,
    /// Scans still to send (`None`: unlimited).
    remaining: Option<u8>,
    /// Revolutions to skip before the next transmitted scan.
    skip: u8,
}

/// A virtual URG-04LX.
#[derive(Debug, Clone)]
pub struct VirtualUrg {
    /// What `VV` reports.
    pub version: VersionInfo,
    /// What `PP` reports.
    pub parameters: SensorParameters,
    /// Largest step a request may name (768 on the URG-04LX).
    pub max_step: u16,
    scip20: bool,
    laser_on: bool,
    stream: Option<Stream>,
    line: Vec<u8>,
    /// Set when a received line overran the line buffer; the line is discarded.
    line_overrun: bool,
}

/// Longest command line the device accepts before discarding it.
const MAX_LINE: usize = 64;

impl VirtualUrg {
    /// A URG-04LX already in SCIP 2.0 mode, laser off.
    pub fn urg_04lx() -> Self {
        VirtualUrg {
            version: VersionInfo {
                vendor: String::from("Hokuyo Automatic Co.,Ltd."),
                product: String::from("SOKUIKI Sensor URG-04LX"),
                firmware: String::from("3.1.00(18/Jan./2007)"),
                protocol: String::from("SCIP 2.0"),
                serial: String::from("H0614967"),
            },
            parameters: SensorParameters::urg_04lx(),
            max_step: 768,
            scip20: true,
            laser_on: false,
            stream: None,
            line: Vec::with_capacity(MAX_LINE),
            line_overrun: false,
        }
    }

    /// Starts in SCIP 1.1 mode (the factory setting of older units): only the
    /// `SCIP2.0` switch is understood until it has been sent.
    pub fn in_scip11(mut self) -> Self {
        self.scip20 = false;
        self
    }

    /// Whether the laser is on.
    pub fn laser_on(&self) -> bool {
        self.laser_on
    }

    /// Whether an `MD`/`MS` stream is running.
    pub fn is_streaming(&self) -> bool {
        self.stream.is_some()
    }

    /// Takes raw bytes from the host; answers each complete command line (LF,
    /// CR or CR LF terminated). `ranges_by_step` and `timestamp` feed `GD`/`GS`.
    pub fn receive(&mut self, bytes: &[u8], ranges_by_step: &[u32], timestamp: u32, out: &mut Vec<u8>) {
        for &b in bytes {
            if b == b'\n' || b == b'\r' {
                if self.line_overrun {
                    self.line_overrun = false;
                } else if !self.line.is_empty() {
                    let line = core::mem::take(&mut self.line);
                    self.respond(&line, ranges_by_step, timestamp, out);
                    self.line = line;
                }
                self.line.clear();
            } else if self.line.len() < MAX_LINE {
                self.line.push(b);
            } else {
                self.line_overrun = true;
            }
        }
    }

    fn info_fields(&self, kind: CommandKind, timestamp: u32) -> Vec<(&'static str, String)> {
        let p = &self.parameters;
        match kind {
            CommandKind::Version => vec![
                ("VEND", self.version.vendor.clone()),
                ("PROD", self.version.product.clone()),
                ("FIRM", self.version.firmware.clone()),
                ("PROT", self.version.protocol.clone()),
                ("SERI", self.version.serial.clone()),
            ],
            CommandKind::Parameters => vec![
                ("MODL", p.model.clone()),
                ("DMIN", p.min_range_mm.to_string()),
                ("DMAX", p.max_range_mm.to_string()),
                ("ARES", p.steps_per_revolution.to_string()),
                ("AMIN", p.first_step.to_string()),
                ("AMAX", p.last_step.to_string()),
                ("AFRT", p.front_step.to_string()),
                ("SCAN", p.motor_rpm.to_string()),
            ],
            _ => {
                let mut ts = [b'0'; 4];
                let _ = encode(timestamp & 0x00FF_FFFF, Width::Four, &mut ts);
                vec![
                    ("MODL", p.model.clone()),
                    ("LASR", String::from(if self.laser_on { "ON" } else { "OFF" })),
                    ("SCSP", format!("Initial({}[rpm])", p.motor_rpm)),
                    ("MESM", String::from(if self.stream.is_some() { "Measuring" } else { "IDLE" })),
                    ("SBPS", String::from("19200[bps]")),
                    ("TIME", String::from_utf8_lossy(&ts).into_owned()),
                    ("STAT", String::from("Sensor works well.")),
                ]
            }
        }
    }

    fn command_error_status(e: &CommandError) -> [u8; 2] {
        match e {
            CommandError::NonNumeric { field: "start step" } => *b"01",
            CommandError::NonNumeric { field: "end step" } => *b"02",
            CommandError::NonNumeric { field: "cluster count" } => *b"03",
            CommandError::NonNumeric { field: "scan interval" } => *b"06",
            CommandError::NonNumeric { .. } => *b"07",
            CommandError::MissingParameters { .. } => *b"0C",
            CommandError::TrailingGarbage => *b"0F",
            CommandError::TagTooLong(_) => *b"0G",
            CommandError::TagInvalidChar(_) => *b"0H",
            _ => *b"0E",
        }
    }

    /// Answers one command line (terminator removed).
    pub fn respond(&mut self, line: &[u8], ranges_by_step: &[u32], timestamp: u32, out: &mut Vec<u8>) {
        if !self.scip20 {
            if line == b"SCIP2.0" {
                self.scip20 = true;
                // SCIP 1.1 reply format: one status character, no check character.
                out.extend_from_slice(b"SCIP2.0\n0\n\n");
            } else {
                // SCIP 1.1 error reply.
                out.extend_from_slice(line);
                out.extend_from_slice(b"\nE\n\n");
            }
            return;
        }
        let (command, tag) = match parse_command(line) {
            Ok(c) => c,
            Err(e) => return encode_status_reply(line, Self::command_error_status(&e), out),
        };
        match command {
            Command::Simple(kind) => self.simple(kind, line, timestamp, out),
            Command::Scan(req) => {
                if req.end_step > self.max_step {
                    return encode_status_reply(line, *b"04", out);
                }
                if req.start_step > req.end_step {
                    return encode_status_reply(line, *b"05", out);
                }
                if req.kind.is_continuous() {
                    self.laser_on = true;
                    self.stream = Some(Stream {
                        request: req,
                        tag: tag.to_vec(),
                        remaining: (req.num_scans != 0).then_some(req.num_scans),
                        skip: 0,
                    });
                    encode_status_reply(line, *b"00", out);
                } else if !self.laser_on {
                    encode_status_reply(line, *b"10", out);
                } else {
                    let width = if req.kind.is_two_char() { Width::Two } else { Width::Three };
                    let values = scan_values(&req, ranges_by_step, self.parameters.min_range_mm);
                    encode_scan_reply(line, *b"00", timestamp, values, width, out);
                }
            }
        }
    }

    fn simple(&mut self, kind: CommandKind, line: &[u8], timestamp: u32, out: &mut Vec<u8>) {
        match kind {
            CommandKind::Scip20 => encode_status_reply(line, *b"0E", out),
            CommandKind::Version | CommandKind::Parameters | CommandKind::State => {
                let fields = self.info_fields(kind, timestamp);
                let borrowed: Vec<(&str, &str)> = fields.iter().map(|(k, v)| (*k, v.as_str())).collect();
                encode_info_reply(line, &borrowed, out);
            }
            CommandKind::LaserOn => {
                let status = if self.laser_on { *b"02" } else { *b"00" };
                self.laser_on = true;
                encode_status_reply(line, status, out);
            }
            CommandKind::LaserOff | CommandKind::Reset | CommandKind::PartialReset => {
                self.laser_on = false;
                self.stream = None;
                encode_status_reply(line, *b"00", out);
            }
            // Scan kinds always parse as `Command::Scan`.
            _ => encode_status_reply(line, *b"0E", out),
        }
    }

    /// One revolution of the mirror: if streaming, and this revolution is not
    /// skipped by the scan interval, appends the scan reply. Returns whether
    /// a scan was sent.
    pub fn tick(&mut self, ranges_by_step: &[u32], timestamp: u32, out: &mut Vec<u8>) -> bool {
        let min_valid = self.parameters.min_range_mm;
        let Some(stream) = self.stream.as_mut() else {
            return false;
        };
        if stream.skip > 0 {
            stream.skip -= 1;
            return false;
        }
        stream.skip = stream.request.scan_interval;
        let remaining = match stream.remaining {
            Some(n) => n.saturating_sub(1),
            None => 0,
        };
        // The echo of a streamed scan counts the scans still to come.
        let echo_req = ScanRequest { num_scans: remaining, ..stream.request };
        let mut echo = [0u8; MAX_COMMAND_LEN];
        let n = encode_command(&Command::Scan(echo_req), &stream.tag, &mut echo).unwrap_or(1);
        let echo = echo.get(..n.saturating_sub(1)).unwrap_or_default();
        let width = if stream.request.kind.is_two_char() { Width::Two } else { Width::Three };
        let values = scan_values(&stream.request, ranges_by_step, min_valid);
        encode_scan_reply(echo, *b"99", timestamp, values, width, out);
        if stream.remaining.is_some() {
            stream.remaining = Some(remaining);
            if remaining == 0 {
                self.stream = None;
                self.laser_on = false;
            }
        }
        true
    }
}

/// Runs `device` on `transport` until `stop` is set or the transport fails:
/// answers commands as they arrive and, every `period` (100 ms on the real
/// sensor), lets `scene` fill the per-step ranges and ticks the device.
/// Time stamps start at `start_timestamp` and wrap at 24 bits.
pub fn serve<T: Transport>(
    device: &mut VirtualUrg,
    transport: &mut T,
    mut scene: impl FnMut(u32, &mut Vec<u32>),
    period: Duration,
    start_timestamp: u32,
    stop: &AtomicBool,
) -> io::Result<()> {
    let t0 = Instant::now();
    let now_ts = || start_timestamp.wrapping_add(t0.elapsed().as_millis() as u32) & 0x00FF_FFFF;
    let mut ranges = Vec::with_capacity(usize::from(device.max_step) + 1);
    // GD/GS return the latest completed revolution, stamped with its own time.
    let mut scan_ts = now_ts();
    scene(scan_ts, &mut ranges);
    let mut out = Vec::with_capacity(8192);
    let mut buf = [0u8; 256];
    let mut next_tick = deadline_after(Instant::now(), period);
    while !stop.load(Ordering::Relaxed) {
        let wait = next_tick.saturating_duration_since(Instant::now()).min(Duration::from_millis(20));
        let n = transport.read_timeout(&mut buf, wait)?;
        out.clear();
        if n > 0 {
            device.receive(buf.get(..n).unwrap_or_default(), &ranges, scan_ts, &mut out);
        }
        let now = Instant::now();
        if now >= next_tick {
            // A stalled thread skips the revolutions it missed, as the sensor's own
            // clock would: no burst of scans with one timestamp.
            next_tick = deadline_after(next_tick, period);
            if next_tick <= now {
                next_tick = deadline_after(now, period);
            }
            scan_ts = now_ts();
            scene(scan_ts, &mut ranges);
            device.tick(&ranges, scan_ts, &mut out);
        }
        if !out.is_empty() {
            transport.write_all(&out)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cluster_takes_smallest_valid() {
        assert_eq!(cluster_value(&[500, 3, 400], 20), 400);
        assert_eq!(cluster_value(&[7, 3], 20), 7);
        let req = ScanRequest { kind: CommandKind::Gd, start_step: 1, end_step: 5, cluster: 2, scan_interval: 0, num_scans: 0 };
        let v: Vec<u32> = scan_values(&req, &[0, 100, 90, 80, 70, 60], 20).collect();
        assert_eq!(v, vec![90, 70, 60]);
        // Steps beyond the data read as 0.
        let v: Vec<u32> = scan_values(&req, &[0, 100, 90], 20).collect();
        assert_eq!(v, vec![90, 0, 0]);
    }
}
