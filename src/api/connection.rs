//! The idle and header-read timeouts of one HTTP/1 connection.
//!
//! hyper has one timer for both: its header-read timeout starts when it begins waiting for a
//! request, so a kept-alive connection could idle no longer than a client may take to send its
//! headers. Here the two are separate: hyper's timer is given a [`ConnectionTimer`] that knows
//! when the connection last read a byte ([`Watched`]). While nothing has arrived the deadline
//! is `server.idle_timeout_ms` after the wait began; from the first byte of a request on it is
//! `server.header_read_timeout_ms` after that byte. A slow client (headers trickling in) and
//! an idle one are both closed, each after its own bound.

use hyper::rt::{Sleep, Timer};
use std::future::Future;
use std::pin::Pin;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::task::{Context, Poll};
use std::time::{Duration, Instant};
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};

/// When the connection last read a byte.
#[derive(Debug)]
struct Activity {
    opened: Instant,
    /// Nanoseconds after `opened` of the last read that returned data.
    last_read_nanos: AtomicU64,
}

impl Activity {
    fn last_read(&self) -> Instant {
        self.opened + Duration::from_nanos(self.last_read_nanos.load(Ordering::Relaxed))
    }

    fn touch(&self) {
        let nanos = u64::try_from(self.opened.elapsed().as_nanos()).unwrap_or(u64::MAX);
        self.last_read_nanos.store(nanos, Ordering::Relaxed);
    }
}

/// A connection's I/O, noting when it reads.
#[derive(Debug)]
pub struct Watched<T> {
    io: T,
    activity: Arc<Activity>,
}

/// The timers of one connection: `header_read` from a request's first byte, `idle` before it.
#[derive(Debug, Clone)]
pub struct ConnectionTimer {
    activity: Arc<Activity>,
    header_read: Duration,
    idle: Duration,
}

/// Wraps `io` and makes the timer hyper is to use for it.
pub fn watch<T>(io: T, header_read: Duration, idle: Duration) -> (Watched<T>, ConnectionTimer) {
    let activity = Arc::new(Activity {
        opened: Instant::now(),
        last_read_nanos: AtomicU64::new(0),
    });
    let timer = ConnectionTimer {
        activity: activity.clone(),
        header_read,
        idle,
    };
    (Watched { io, activity }, timer)
}

impl<T: AsyncRead + Unpin> AsyncRead for Watched<T> {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<std::io::Result<()>> {
        let before = buf.filled().len();
        let polled = Pin::new(&mut self.io).poll_read(cx, buf);
        if matches!(polled, Poll::Ready(Ok(()))) && buf.filled().len() > before {
            self.activity.touch();
        }
        polled
    }
}

impl<T: AsyncWrite + Unpin> AsyncWrite for Watched<T> {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<std::io::Result<usize>> {
        Pin::new(&mut self.io).poll_write(cx, buf)
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        Pin::new(&mut self.io).poll_flush(cx)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        Pin::new(&mut self.io).poll_shutdown(cx)
    }

    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[std::io::IoSlice<'_>],
    ) -> Poll<std::io::Result<usize>> {
        Pin::new(&mut self.io).poll_write_vectored(cx, bufs)
    }

    fn is_write_vectored(&self) -> bool {
        self.io.is_write_vectored()
    }
}

impl Timer for ConnectionTimer {
    fn sleep(&self, duration: Duration) -> Pin<Box<dyn Sleep>> {
        Box::pin(Plain(Box::pin(tokio::time::sleep(duration))))
    }

    /// hyper asks for one deadline only on an HTTP/1 connection: the header-read timeout,
    /// `now + header_read`, when it starts waiting for a request.
    fn sleep_until(&self, deadline: Instant) -> Pin<Box<dyn Sleep>> {
        let waiting_since = deadline.checked_sub(self.header_read).unwrap_or(deadline);
        let idle_deadline = waiting_since + self.idle;
        Box::pin(RequestDeadline {
            activity: self.activity.clone(),
            waiting_since,
            header_read: self.header_read,
            first_byte: None,
            sleep: Box::pin(tokio::time::sleep_until(idle_deadline.into())),
        })
    }
}

/// A plain sleep (hyper does not ask for one on HTTP/1; kept for completeness of the trait).
struct Plain(Pin<Box<tokio::time::Sleep>>);

impl Future for Plain {
    type Output = ();
    fn poll(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<()> {
        self.0.as_mut().poll(cx)
    }
}

impl Sleep for Plain {}

/// The deadline of the wait for one request: `idle` after the wait began while no byte has
/// come, `header_read` after the first byte once one has. hyper polls it each time the
/// connection wakes, which a read does, so the first byte is seen as it arrives.
struct RequestDeadline {
    activity: Arc<Activity>,
    waiting_since: Instant,
    header_read: Duration,
    first_byte: Option<Instant>,
    sleep: Pin<Box<tokio::time::Sleep>>,
}

impl Future for RequestDeadline {
    type Output = ();
    fn poll(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<()> {
        if self.first_byte.is_none() {
            let last_read = self.activity.last_read();
            if last_read > self.waiting_since {
                self.first_byte = Some(last_read);
                let header_deadline = last_read + self.header_read;
                self.sleep.as_mut().reset(header_deadline.into());
            }
        }
        self.sleep.as_mut().poll(cx)
    }
}

impl Sleep for RequestDeadline {}
