//! What bounds one connection: its idle and header-read timeouts, and a watchdog that closes
//! HTTP/2 connections with no request.
//!
//! **HTTP/1.** hyper has one timer for both timeouts: its header-read timeout starts when it
//! begins waiting for a request, so a kept-alive connection could idle no longer than a client
//! may take to send its headers. Here the two are separate: hyper's timer is given a
//! [`ConnectionTimer`] that knows when the connection last read a byte ([`Watched`]). While
//! nothing has arrived the deadline is `server.idle_timeout_ms` after the wait began; from the
//! first byte of a request on it is `server.header_read_timeout_ms` after that byte. A slow
//! client (headers trickling in) and an idle one are both closed, each after its own bound.
//!
//! **HTTP/2** (h2c with prior knowledge; hyper switches to it on the preface). hyper's HTTP/1
//! timer no longer applies, and frames that are not requests (PING, SETTINGS, a HEADERS
//! frame whose CONTINUATION never comes) keep a connection busy without ever reaching the
//! service. The [`Watchdog`] counts the connection's requests instead: the service is wrapped
//! ([`Watchdog::count`]) so that a request is in progress from the call until its answer's
//! body is dropped (sent to its end, or reset). [`Watchdog::idle`] completes once an HTTP/2
//! connection has had no request in progress for `server.idle_timeout_ms`; the server then
//! shuts it down gracefully (GOAWAY), and drops it if it is still open after
//! [`Watchdog::quiet_for`] the grace period (`server.header_read_timeout_ms` with no request
//! in progress). A request in progress, a streamed answer or a body still arriving, is never
//! cut by the watchdog; hyper's HTTP/2 keep-alive pings (`server.http2_keepalive_interval_ms`)
//! close a connection whose peer stopped answering, and `server.http2_max_streams` caps the
//! streams open at once on one connection.
//!
//! **Both.** A write that has waited `server.stream_idle_timeout_ms` for a client that has
//! sent nothing meanwhile fails ([`Watched`]), and hyper closes the connection: a client that
//! never reads its answer holds neither the connection nor the answer's memory for longer.

use hyper::body::{Body, Frame, Incoming, SizeHint};
use hyper::rt::{Sleep, Timer};
use hyper::{Request, Response};
use std::future::Future;
use std::pin::Pin;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;
use std::task::{Context, Poll};
use std::time::{Duration, Instant};
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};

/// The client's first bytes on an HTTP/2 connection with prior knowledge (RFC 9113, 3.4).
const PREFACE: &[u8] = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n";

/// What one connection has done: when it last read a byte, whether it speaks HTTP/2, and its
/// requests in progress.
#[derive(Debug)]
struct Activity {
    opened: Instant,
    /// Nanoseconds after `opened` of the last read that returned data.
    last_read_nanos: AtomicU64,
    /// The first bytes read were the HTTP/2 preface.
    http2: AtomicBool,
    /// Requests whose answer has not been sent to its end.
    in_progress: AtomicUsize,
    /// Nanoseconds after `opened` of the last request's start or end.
    last_request_nanos: AtomicU64,
}

impl Activity {
    fn since_opened(&self) -> u64 {
        u64::try_from(self.opened.elapsed().as_nanos()).unwrap_or(u64::MAX)
    }

    fn at(&self, nanos: &AtomicU64) -> Instant {
        self.opened + Duration::from_nanos(nanos.load(Ordering::SeqCst))
    }

    fn last_read(&self) -> Instant {
        self.at(&self.last_read_nanos)
    }

    fn touch(&self) {
        self.last_read_nanos
            .store(self.since_opened(), Ordering::Relaxed);
    }

    /// Since when no request has been in progress; `None` while one is.
    fn quiet_since(&self) -> Option<Instant> {
        (self.in_progress.load(Ordering::SeqCst) == 0).then(|| self.at(&self.last_request_nanos))
    }
}

/// A connection's I/O, noting when it reads and whether it began with the HTTP/2 preface.
#[derive(Debug)]
pub struct Watched<T> {
    io: T,
    activity: Arc<Activity>,
    /// Bytes of [`PREFACE`] matched so far; `usize::MAX` once a byte did not match.
    preface_matched: usize,
    /// Longest a write may wait with nothing read (`server.stream_idle_timeout_ms`).
    write_stall: Duration,
    /// Since when the write in progress has been waiting for the client.
    blocked_since: Option<Instant>,
    stall_timer: Option<Pin<Box<tokio::time::Sleep>>>,
}

impl<T> Watched<T> {
    /// Compares the bytes just read with the rest of [`PREFACE`].
    fn sniff(&mut self, read: &[u8]) {
        let matched = self.preface_matched;
        if matched >= PREFACE.len() {
            return;
        }
        let expected = &PREFACE[matched..];
        let n = read.len().min(expected.len());
        if read[..n] != expected[..n] {
            self.preface_matched = usize::MAX;
            return;
        }
        self.preface_matched = matched + n;
        if self.preface_matched == PREFACE.len() {
            self.activity.http2.store(true, Ordering::SeqCst);
        }
    }
}

/// The timers of one connection: `header_read` from a request's first byte, `idle` before it.
#[derive(Debug, Clone)]
pub struct ConnectionTimer {
    activity: Arc<Activity>,
    header_read: Duration,
    idle: Duration,
}

/// Wraps `io` (its writes bounded by `write_stall`) and makes the timer hyper is to use for it
/// on HTTP/1, and the connection's watchdog.
pub fn watch<T>(
    io: T,
    header_read: Duration,
    idle: Duration,
    write_stall: Duration,
) -> (Watched<T>, ConnectionTimer, Watchdog) {
    let activity = Arc::new(Activity {
        opened: Instant::now(),
        last_read_nanos: AtomicU64::new(0),
        http2: AtomicBool::new(false),
        in_progress: AtomicUsize::new(0),
        last_request_nanos: AtomicU64::new(0),
    });
    let timer = ConnectionTimer {
        activity: activity.clone(),
        header_read,
        idle,
    };
    let watchdog = Watchdog {
        activity: activity.clone(),
        idle,
    };
    let watched = Watched {
        io,
        activity,
        preface_matched: 0,
        write_stall,
        blocked_since: None,
        stall_timer: None,
    };
    (watched, timer, watchdog)
}

/// The requests of one connection, and when it has been idle long enough to be closed.
#[derive(Debug, Clone)]
pub struct Watchdog {
    activity: Arc<Activity>,
    idle: Duration,
}

impl Watchdog {
    /// `service`, with each request counted as in progress until its answer's body is dropped.
    pub fn count<S>(&self, service: S) -> Counted<S> {
        Counted {
            inner: service,
            activity: self.activity.clone(),
        }
    }

    /// Completes once no request has been in progress for `period`, counted from now at the
    /// earliest (the grace period of a connection being shut down).
    pub async fn quiet_for(&self, period: Duration) {
        self.quiet_from(Instant::now(), period).await;
    }

    /// Completes once no request has been in progress for `period`, counted from `from` at
    /// the earliest.
    async fn quiet_from(&self, from: Instant, period: Duration) {
        loop {
            match self.activity.quiet_since().map(|since| since.max(from)) {
                Some(since) if since.elapsed() >= period => return,
                Some(since) => tokio::time::sleep_until((since + period).into()).await,
                None => tokio::time::sleep(period).await,
            }
        }
    }

    /// Completes once an HTTP/2 connection has had no request in progress for the idle
    /// timeout; never on HTTP/1, which hyper's own timer ([`ConnectionTimer`]) bounds.
    pub async fn idle(&self) {
        loop {
            self.quiet_from(self.activity.opened, self.idle).await;
            if self.activity.http2.load(Ordering::SeqCst) {
                return;
            }
            // No byte yet, or HTTP/1: look again one idle period later (an HTTP/2 preface
            // may still come, after hyper has read the start of it as HTTP/1).
            tokio::time::sleep(self.idle).await;
        }
    }
}

/// A request in progress on its connection, until dropped.
#[derive(Debug)]
struct InProgress(Arc<Activity>);

impl InProgress {
    fn start(activity: &Arc<Activity>) -> Self {
        activity.in_progress.fetch_add(1, Ordering::SeqCst);
        activity
            .last_request_nanos
            .store(activity.since_opened(), Ordering::SeqCst);
        Self(activity.clone())
    }
}

impl Drop for InProgress {
    fn drop(&mut self) {
        let activity = &self.0;
        activity
            .last_request_nanos
            .store(activity.since_opened(), Ordering::SeqCst);
        activity.in_progress.fetch_sub(1, Ordering::SeqCst);
    }
}

/// A hyper service whose requests the [`Watchdog`] counts.
#[derive(Debug, Clone)]
pub struct Counted<S> {
    inner: S,
    activity: Arc<Activity>,
}

impl<S, B> hyper::service::Service<Request<Incoming>> for Counted<S>
where
    S: hyper::service::Service<Request<Incoming>, Response = Response<B>>,
    S::Future: Send + 'static,
{
    type Response = Response<Tracked<B>>;
    type Error = S::Error;
    type Future = Pin<Box<dyn Future<Output = Result<Self::Response, S::Error>> + Send>>;

    fn call(&self, request: Request<Incoming>) -> Self::Future {
        let in_progress = InProgress::start(&self.activity);
        let answer = self.inner.call(request);
        Box::pin(async move {
            let response = answer.await?;
            Ok(response.map(|body| Tracked {
                body,
                _in_progress: in_progress,
            }))
        })
    }
}

/// An answer's body, its request in progress until it is dropped.
#[derive(Debug)]
pub struct Tracked<B> {
    body: B,
    _in_progress: InProgress,
}

impl<B: Body + Unpin> Body for Tracked<B> {
    type Data = B::Data;
    type Error = B::Error;

    fn poll_frame(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<Frame<Self::Data>, Self::Error>>> {
        Pin::new(&mut self.body).poll_frame(cx)
    }

    fn is_end_stream(&self) -> bool {
        self.body.is_end_stream()
    }

    fn size_hint(&self) -> SizeHint {
        self.body.size_hint()
    }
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
            if self.preface_matched < PREFACE.len() {
                let read = &buf.filled()[before..];
                self.sniff(read);
            }
        }
        polled
    }
}

impl<T> Watched<T> {
    /// `polled` (a write or flush of the connection), or an error once the client has taken no
    /// byte of what the server writes, and sent none, for the write-stall bound: the connection
    /// is then closed, and the answer it held (and its place in the answer memory budget) with
    /// it. A client reading slowly but steadily, or still sending its body, is not stalled.
    fn unless_stalled<R>(
        &mut self,
        cx: &mut Context<'_>,
        polled: Poll<std::io::Result<R>>,
    ) -> Poll<std::io::Result<R>> {
        if polled.is_ready() {
            self.blocked_since = None;
            return polled;
        }
        let since = *self.blocked_since.get_or_insert_with(Instant::now);
        let deadline = since.max(self.activity.last_read()) + self.write_stall;
        if Instant::now() >= deadline {
            return Poll::Ready(Err(std::io::Error::new(
                std::io::ErrorKind::TimedOut,
                format!(
                    "the client took no byte of its answer for {} ms (server.stream_idle_timeout_ms)",
                    self.write_stall.as_millis()
                ),
            )));
        }
        let sleep = self
            .stall_timer
            .get_or_insert_with(|| Box::pin(tokio::time::sleep_until(deadline.into())));
        if sleep.deadline() != deadline.into() {
            sleep.as_mut().reset(deadline.into());
        }
        // Woken at the deadline, to look again.
        let _ = sleep.as_mut().poll(cx);
        Poll::Pending
    }
}

impl<T: AsyncWrite + Unpin> AsyncWrite for Watched<T> {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<std::io::Result<usize>> {
        let polled = Pin::new(&mut self.io).poll_write(cx, buf);
        self.unless_stalled(cx, polled)
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        let polled = Pin::new(&mut self.io).poll_flush(cx);
        self.unless_stalled(cx, polled)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        Pin::new(&mut self.io).poll_shutdown(cx)
    }

    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[std::io::IoSlice<'_>],
    ) -> Poll<std::io::Result<usize>> {
        let polled = Pin::new(&mut self.io).poll_write_vectored(cx, bufs);
        self.unless_stalled(cx, polled)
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
