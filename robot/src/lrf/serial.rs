//! A serial device (or pseudo-terminal) as a [`Transport`].
//!
//! Uses `nix` for termios and `poll`: it is already this crate's syscall
//! wrapper (the SLCAN backend uses the same `term`/`poll` features), it offers
//! safe wrappers so this crate stays `forbid(unsafe_code)`, and its `openpty`
//! lets tests stand up a virtual sensor on a real pty pair.

use crate::lrf::transport::{deadline_after, Transport};
use nix::fcntl::OFlag;
use nix::poll::{poll, PollFd, PollFlags, PollTimeout};
use nix::sys::termios::{cfmakeraw, cfsetspeed, tcflush, tcgetattr, tcsetattr, BaudRate, FlushArg, SetArg};
use std::fs::{File, OpenOptions};
use std::io::{self, Read, Write};
use std::os::fd::AsFd;
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;
use std::time::{Duration, Instant};

/// A tty opened read/write, in raw mode.
#[derive(Debug)]
pub struct SerialPort {
    file: File,
}

fn baud_rate(bps: u32) -> io::Result<BaudRate> {
    Ok(match bps {
        9600 => BaudRate::B9600,
        19200 => BaudRate::B19200,
        38400 => BaudRate::B38400,
        57600 => BaudRate::B57600,
        115200 => BaudRate::B115200,
        230400 => BaudRate::B230400,
        _ => return Err(io::Error::new(io::ErrorKind::InvalidInput, format!("unsupported bit rate {bps}"))),
    })
}

impl SerialPort {
    /// Opens `path` in raw mode without changing its bit rate (the URG-04LX's
    /// USB port ignores it; a pty has none).
    pub fn open(path: impl AsRef<Path>) -> io::Result<Self> {
        SerialPort::open_with(path, None)
    }

    /// Opens `path` in raw mode at `bps` (the URG-04LX's RS-232 port starts at 19200).
    pub fn open_with_baud(path: impl AsRef<Path>, bps: u32) -> io::Result<Self> {
        SerialPort::open_with(path, Some(bps))
    }

    fn open_with(path: impl AsRef<Path>, bps: Option<u32>) -> io::Result<Self> {
        // NOCTTY: the sensor must never become our controlling terminal.
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .custom_flags(OFlag::O_NOCTTY.bits())
            .open(path)?;
        let port = SerialPort::configure(file, bps)?;
        // Stale bytes from before we opened would only confuse the decoder.
        tcflush(port.file.as_fd(), FlushArg::TCIFLUSH).map_err(io::Error::from)?;
        Ok(port)
    }

    /// Puts an already-open tty into raw mode.
    pub fn from_tty(file: File) -> io::Result<Self> {
        SerialPort::configure(file, None)
    }

    /// Wraps a file without touching its terminal settings (for the master side of
    /// a pty, whose settings belong to the slave); only makes it non-blocking.
    pub fn wrap(file: File) -> io::Result<Self> {
        set_nonblocking(&file)?;
        Ok(SerialPort { file })
    }

    fn configure(file: File, bps: Option<u32>) -> io::Result<Self> {
        let mut t = tcgetattr(file.as_fd()).map_err(io::Error::from)?;
        // Raw: no echo, no line editing, no LF→CR LF, 8 data bits.
        cfmakeraw(&mut t);
        if let Some(bps) = bps {
            cfsetspeed(&mut t, baud_rate(bps)?).map_err(io::Error::from)?;
        }
        tcsetattr(file.as_fd(), SetArg::TCSANOW, &t).map_err(io::Error::from)?;
        set_nonblocking(&file)?;
        Ok(SerialPort { file })
    }

    /// The underlying file.
    pub fn file(&self) -> &File {
        &self.file
    }
}

/// Longest a write waits for the other end to take bytes: a reader that stopped
/// reading (a hung host, a test that failed) must not block the writer for ever.
pub const WRITE_TIMEOUT: Duration = Duration::from_secs(1);

/// Non-blocking, so that waits come from `poll` with a deadline.
fn set_nonblocking(file: &File) -> io::Result<()> {
    use nix::fcntl::{fcntl, FcntlArg};
    let flags = fcntl(file.as_fd(), FcntlArg::F_GETFL).map_err(io::Error::from)?;
    let flags = OFlag::from_bits_truncate(flags) | OFlag::O_NONBLOCK;
    fcntl(file.as_fd(), FcntlArg::F_SETFL(flags)).map_err(io::Error::from)?;
    Ok(())
}

/// Waits until the file is ready for `flags`; `false` at the deadline.
fn wait(file: &File, flags: PollFlags, deadline: Instant) -> io::Result<bool> {
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let mut fds = [PollFd::new(file.as_fd(), flags)];
        match poll(&mut fds, poll_timeout(left)) {
            Ok(0) => return Ok(false),
            Ok(_) => return Ok(true),
            Err(nix::errno::Errno::EINTR) => {}
            Err(e) => return Err(e.into()),
        }
    }
}

/// Milliseconds for `poll`, rounded up so a short timeout still waits.
fn poll_timeout(d: Duration) -> PollTimeout {
    let ms = d.as_nanos().div_ceil(1_000_000);
    PollTimeout::try_from(ms).unwrap_or(PollTimeout::MAX)
}

impl Transport for SerialPort {
    fn write_all(&mut self, mut bytes: &[u8]) -> io::Result<()> {
        let deadline = deadline_after(Instant::now(), WRITE_TIMEOUT);
        while !bytes.is_empty() {
            match self.file.write(bytes) {
                Ok(0) => return Err(io::Error::new(io::ErrorKind::WriteZero, "device closed")),
                Ok(n) => bytes = bytes.get(n..).unwrap_or_default(),
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                    if !wait(&self.file, PollFlags::POLLOUT, deadline)? {
                        return Err(io::Error::new(io::ErrorKind::TimedOut, format!("the other end took no bytes for {WRITE_TIMEOUT:?}")));
                    }
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
        }
        Ok(())
    }

    fn read_timeout(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        if buf.is_empty() {
            return Ok(0);
        }
        let deadline = deadline_after(Instant::now(), timeout);
        loop {
            if !wait(&self.file, PollFlags::POLLIN, deadline)? {
                return Ok(0);
            }
            match self.file.read(buf) {
                // Readable yet empty: end of file, the device is gone.
                Ok(0) => return Err(io::Error::new(io::ErrorKind::UnexpectedEof, "device closed")),
                Ok(n) => return Ok(n),
                Err(e) if matches!(e.kind(), io::ErrorKind::Interrupted | io::ErrorKind::WouldBlock) => {}
                Err(e) => return Err(e),
            }
            if Instant::now() >= deadline {
                return Ok(0);
            }
        }
    }
}
