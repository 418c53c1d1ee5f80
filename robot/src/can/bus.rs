//! The bus trait every backend implements, and its bridge to `embedded_can`.
//!
//! [`CanBus`] adds explicit timeouts to what `embedded_can` offers: the
//! control loop must never block forever on a silent bus. Each backend also
//! implements [`embedded_can::blocking::Can`] and [`embedded_can::nb::Can`]
//! (through the `impl_embedded_can!` macro) so generic embedded-can code drives it.
//!
//! Error frames are never returned as frames from receive: they come out as
//! `Err(CanError::from(error_frame))`, like the `socketcan` crate does.

use std::time::{Duration, Instant};

use super::error::CanError;
use super::frame::CanFrame;

/// A CAN bus endpoint with blocking (timeout) and non-blocking operations.
pub trait CanBus {
    /// Queues `frame` for transmission, waiting at most `timeout` for room.
    fn send_timeout(&mut self, frame: &CanFrame, timeout: Duration) -> Result<(), CanError>;

    /// Waits at most `timeout` for the next frame; `Err(CanError::Timeout)` if none.
    fn recv_timeout(&mut self, timeout: Duration) -> Result<CanFrame, CanError>;

    /// Queues `frame` if that is possible right now, else `WouldBlock`.
    fn try_send(&mut self, frame: &CanFrame) -> nb::Result<(), CanError>;

    /// Returns a frame if one is ready now, else `WouldBlock`.
    fn try_recv(&mut self) -> nb::Result<CanFrame, CanError>;
}

impl<B: CanBus + ?Sized> CanBus for &mut B {
    fn send_timeout(&mut self, frame: &CanFrame, timeout: Duration) -> Result<(), CanError> {
        (**self).send_timeout(frame, timeout)
    }
    fn recv_timeout(&mut self, timeout: Duration) -> Result<CanFrame, CanError> {
        (**self).recv_timeout(timeout)
    }
    fn try_send(&mut self, frame: &CanFrame) -> nb::Result<(), CanError> {
        (**self).try_send(frame)
    }
    fn try_recv(&mut self) -> nb::Result<CanFrame, CanError> {
        (**self).try_recv()
    }
}

impl<B: CanBus + ?Sized> CanBus for Box<B> {
    fn send_timeout(&mut self, frame: &CanFrame, timeout: Duration) -> Result<(), CanError> {
        (**self).send_timeout(frame, timeout)
    }
    fn recv_timeout(&mut self, timeout: Duration) -> Result<CanFrame, CanError> {
        (**self).recv_timeout(timeout)
    }
    fn try_send(&mut self, frame: &CanFrame) -> nb::Result<(), CanError> {
        (**self).try_send(frame)
    }
    fn try_recv(&mut self) -> nb::Result<CanFrame, CanError> {
        (**self).try_recv()
    }
}

/// How long one slice of an "unbounded" embedded-can blocking call waits
/// before it re-arms; the call itself only returns on a frame or an error.
pub const BLOCKING_SLICE: Duration = Duration::from_secs(3600);

/// Blocks until a frame arrives (embedded-can's blocking receive).
pub fn receive_blocking<B: CanBus + ?Sized>(bus: &mut B) -> Result<CanFrame, CanError> {
    loop {
        match bus.recv_timeout(BLOCKING_SLICE) {
            Err(CanError::Timeout) => continue,
            other => return other,
        }
    }
}

/// Blocks until the frame is queued (embedded-can's blocking transmit).
pub fn transmit_blocking<B: CanBus + ?Sized>(bus: &mut B, frame: &CanFrame) -> Result<(), CanError> {
    loop {
        match bus.send_timeout(frame, BLOCKING_SLICE) {
            Err(CanError::Timeout) => continue,
            other => return other,
        }
    }
}

/// A point in time a blocking call must return by.
#[derive(Debug, Clone, Copy)]
pub struct Deadline(Option<Instant>);

impl Deadline {
    /// `timeout` from now (saturating to "never" if the clock would overflow).
    pub fn after(timeout: Duration) -> Self {
        Self(Instant::now().checked_add(timeout))
    }

    /// Time left, zero once passed; `None` means unbounded.
    pub fn remaining(&self) -> Option<Duration> {
        self.0.map(|t| t.saturating_duration_since(Instant::now()))
    }

    /// Whether the deadline has passed.
    pub fn expired(&self) -> bool {
        self.remaining().is_some_and(|d| d.is_zero())
    }
}

/// Implements `embedded_can::blocking::Can` and `embedded_can::nb::Can` for a
/// type that implements [`CanBus`] (a blanket impl is not allowed for foreign
/// traits, hence a macro).
macro_rules! impl_embedded_can {
    ($t:ty) => {
        impl embedded_can::blocking::Can for $t {
            type Frame = $crate::can::frame::CanFrame;
            type Error = $crate::can::error::CanError;

            fn transmit(&mut self, frame: &Self::Frame) -> Result<(), Self::Error> {
                $crate::can::bus::transmit_blocking(self, frame)
            }

            fn receive(&mut self) -> Result<Self::Frame, Self::Error> {
                $crate::can::bus::receive_blocking(self)
            }
        }

        impl embedded_can::nb::Can for $t {
            type Frame = $crate::can::frame::CanFrame;
            type Error = $crate::can::error::CanError;

            /// Never displaces a queued frame, so the `Ok` value is always `None`.
            fn transmit(
                &mut self,
                frame: &Self::Frame,
            ) -> nb::Result<Option<Self::Frame>, Self::Error> {
                $crate::can::bus::CanBus::try_send(self, frame).map(|()| None)
            }

            fn receive(&mut self) -> nb::Result<Self::Frame, Self::Error> {
                $crate::can::bus::CanBus::try_recv(self)
            }
        }
    };
}
pub(crate) use impl_embedded_can;
