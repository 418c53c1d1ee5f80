//! The driver on a real pseudo-terminal: the host opens the slave by path in
//! raw mode, the virtual URG-04LX answers on the master.

use nix::pty::openpty;
use robot::lrf::driver::{Driver, DriverConfig, DriverError};
use robot::lrf::protocol::{CommandKind, SensorParameters};
use robot::lrf::scan::Scan;
use robot::lrf::serial::SerialPort;
use robot::lrf::simulated::{scan_values, serve, VirtualUrg};
use std::fs::File;
use std::os::fd::AsRawFd;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

fn scene(ts: u32, ranges: &mut Vec<u32>) {
    ranges.clear();
    ranges.extend((0..=768u32).map(|s| 20 + (s * 7 + ts) % 5000));
}

#[test]
fn driver_over_a_pty_pair() {
    let pty = openpty(None, None).expect("openpty");
    let path = std::fs::read_link(format!("/proc/self/fd/{}", pty.slave.as_raw_fd())).expect("slave path");
    // Open by path, as for a real /dev/ttyACM0; this sets raw mode on the line.
    let host = SerialPort::open(&path).expect("open slave");
    let mut device_end = SerialPort::wrap(File::from(pty.master)).expect("master");

    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    let sim = std::thread::spawn(move || {
        let mut device = VirtualUrg::urg_04lx().in_scip11();
        let r = serve(&mut device, &mut device_end, scene, Duration::from_millis(20), 1000, &flag);
        (r, device_end)
    });

    let mut driver = Driver::with_config(host, DriverConfig { reply_timeout: Duration::from_secs(1), ..DriverConfig::default() });
    let info = driver.connect().unwrap();
    assert_eq!(info.parameters, SensorParameters::urg_04lx());

    driver.laser_on().unwrap();
    let req = driver.full_scan_request(CommandKind::Gd);
    let mut scan = Scan::new(driver.geometry());
    driver.request_scan(req, &mut scan).unwrap();
    let mut all = Vec::new();
    scene(scan.sensor_timestamp_ms, &mut all);
    let want: Vec<u32> = scan_values(&req, &all, 20).collect();
    assert_eq!(scan.ranges_mm(), &want[..]);

    let md = driver.full_scan_request(CommandKind::Md);
    driver.start_streaming(md).unwrap();
    for _ in 0..5 {
        driver.next_scan(&mut scan, Duration::from_secs(1)).unwrap();
        scene(scan.sensor_timestamp_ms, &mut all);
        let want: Vec<u32> = scan_values(&md, &all, 20).collect();
        assert_eq!(scan.ranges_mm(), &want[..]);
    }

    // The device stops answering but the line stays open: a typed timeout.
    stop.store(true, Ordering::Relaxed);
    let (r, _device_end) = sim.join().unwrap();
    r.unwrap();
    let mut outcome = Ok(());
    for _ in 0..100 {
        outcome = driver.next_scan(&mut scan, Duration::from_millis(100));
        if outcome.is_err() {
            break;
        }
    }
    assert!(matches!(outcome, Err(DriverError::Timeout { waiting_for: CommandKind::Md, .. })), "{outcome:?}");
    assert!(matches!(driver.stop(), Err(DriverError::Timeout { waiting_for: CommandKind::LaserOff, .. })));
}

/// A streaming device whose host stopped reading: the write fails with a timeout
/// (and the device thread can end) instead of blocking for ever.
#[test]
fn a_host_that_stops_reading_times_the_device_write_out() {
    use robot::lrf::transport::Transport;
    let pty = openpty(None, None).expect("openpty");
    // A host in raw mode, as the driver opens it (a canonical-mode line drops
    // what overflows instead of pushing back).
    let _host = SerialPort::from_tty(File::from(pty.slave)).expect("raw slave");
    let mut device_end = SerialPort::wrap(File::from(pty.master)).expect("master");
    let chunk = [b'0'; 4096];
    let t0 = std::time::Instant::now();
    let outcome = (0..10_000).try_for_each(|_| device_end.write_all(&chunk));
    let err = outcome.expect_err("a pty nobody reads cannot take 40 MB");
    assert_eq!(err.kind(), std::io::ErrorKind::TimedOut, "{err}");
    assert!(t0.elapsed() >= robot::lrf::serial::WRITE_TIMEOUT);
}
