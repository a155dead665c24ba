//! The server: bind, serve until stopped, let requests in flight finish.
//!
//! Every connection is bounded, whichever protocol it speaks (see `super::connection`):
//!
//! - **Both:** a cap on open connections (`server.max_connections`, kept below the
//!   descriptor limit; one beyond it is closed at once).
//! - **HTTP/1:** hyper's header-read timeout (`server.header_read_timeout_ms`, from a
//!   request's first byte) and an idle timeout (`server.idle_timeout_ms`, before a request
//!   starts): clients that send nothing, or never finish their headers, are closed.
//! - **HTTP/2** (h2c with prior knowledge): a watchdog closes a connection that has had no
//!   request in progress for `server.idle_timeout_ms` (GOAWAY, then dropped if still open
//!   `server.header_read_timeout_ms` later), whatever else it sends: PINGs, SETTINGS, or a
//!   HEADERS frame it never finishes. Keep-alive pings every
//!   `server.http2_keepalive_interval_ms` close a peer that stopped answering within as long
//!   again, and `server.http2_max_streams` caps the streams open at once on a connection.
//!
//! At shutdown the listener is closed and every connection is shut down gracefully: requests
//! in progress are answered, and a connection still open once it has had none in progress for
//! `server.header_read_timeout_ms` is dropped. [`Application::run_until`] returns when every
//! connection has ended.

use super::connection::{watch, Watchdog};
use super::router::app;
use super::state::AppState;
use crate::config::Settings;
use axum::Router;
use hyper_util::rt::{TokioExecutor, TokioIo, TokioTimer};
use hyper_util::server::conn::auto::Builder;
use hyper_util::server::graceful::GracefulConnection;
use hyper_util::service::TowerToHyperService;
use std::future::Future;
use std::net::SocketAddr;
use std::pin::pin;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::{watch as broadcast, Semaphore};

/// Descriptors kept free below the process's limit for everything but client connections
/// (the listener, log pipes, the blocking pool's files, /proc reads).
const SPARE_DESCRIPTORS: usize = 64;

/// The server: a bound socket and the router.
pub struct Application {
    listener: tokio::net::TcpListener,
    router: Router,
    state: AppState,
    local_addr: SocketAddr,
    header_read_timeout: Duration,
    idle_timeout: Duration,
    /// Longest a write may wait for a client that sends nothing (`server.stream_idle_timeout_ms`).
    write_stall: Duration,
    max_connections: usize,
    http2_max_streams: u32,
    http2_keepalive_interval: Duration,
}

/// `configured`, or the descriptor limit minus [`SPARE_DESCRIPTORS`] if that is lower.
fn connection_cap(configured: usize) -> usize {
    let soft_limit = crate::engine::process::max_open_files().and_then(|n| usize::try_from(n).ok());
    match soft_limit {
        Some(limit) => configured.min(limit.saturating_sub(SPARE_DESCRIPTORS).max(1)),
        None => configured,
    }
}

impl Application {
    /// Binds `settings.server.bind` (port 0 picks a free port) with fresh state.
    ///
    /// # Errors
    /// The address cannot be bound.
    pub async fn build(settings: &Settings) -> std::io::Result<Self> {
        let listener = tokio::net::TcpListener::bind(settings.server.bind).await?;
        let local_addr = listener.local_addr()?;
        let state = AppState::new(settings);
        Ok(Self {
            listener,
            router: app(state.clone()),
            state,
            local_addr,
            header_read_timeout: Duration::from_millis(settings.server.header_read_timeout_ms),
            idle_timeout: Duration::from_millis(settings.server.idle_timeout_ms),
            write_stall: Duration::from_millis(settings.server.stream_idle_timeout_ms),
            max_connections: connection_cap(settings.server.max_connections),
            http2_max_streams: settings.server.http2_max_streams,
            http2_keepalive_interval: Duration::from_millis(
                settings.server.http2_keepalive_interval_ms,
            ),
        })
    }

    /// The bound address.
    pub fn local_addr(&self) -> SocketAddr {
        self.local_addr
    }

    /// The bound port.
    pub fn port(&self) -> u16 {
        self.local_addr.port()
    }

    /// Serves until SIGTERM or Ctrl-C, then lets requests in flight finish.
    ///
    /// # Errors
    /// The server fails (I/O).
    pub async fn run_until_stopped(self) -> std::io::Result<()> {
        self.run_until(shutdown_signal()).await
    }

    /// Serves until `shutdown` completes, then stops accepting connections and returns once
    /// the requests in flight have been answered.
    ///
    /// # Errors
    /// The server fails (I/O).
    pub async fn run_until(
        self,
        shutdown: impl Future<Output = ()> + Send + 'static,
    ) -> std::io::Result<()> {
        tracing::info!(
            address = %self.local_addr,
            max_connections = self.max_connections,
            "listening"
        );
        let mut builder = Builder::new(TokioExecutor::new());
        builder
            .http1()
            .header_read_timeout(self.header_read_timeout);
        builder
            .http2()
            .timer(TokioTimer::new())
            .max_concurrent_streams(self.http2_max_streams)
            .keep_alive_interval(self.http2_keepalive_interval)
            .keep_alive_timeout(self.http2_keepalive_interval);
        // Every connection task holds a receiver: `stop` tells them to shut down, and its
        // `closed()` completes once the last one has ended.
        let (stop, stopping) = broadcast::channel(false);
        let open = Arc::new(Semaphore::new(self.max_connections));
        tokio::pin!(shutdown);
        loop {
            let stream = tokio::select! {
                accepted = self.listener.accept() => match accepted {
                    Ok((stream, _)) => stream,
                    Err(e) => {
                        // Out of descriptors, or a connection reset before it was taken: the
                        // listener itself is fine; pause rather than spin.
                        tracing::warn!(error = %e, "accept failed");
                        tokio::time::sleep(Duration::from_millis(100)).await;
                        continue;
                    }
                },
                () = &mut shutdown => break,
            };
            let Ok(permit) = open.clone().try_acquire_owned() else {
                self.state.metrics().connection_refused();
                drop(stream);
                continue;
            };
            let (stream, timer, watchdog) = watch(
                stream,
                self.header_read_timeout,
                self.idle_timeout,
                self.write_stall,
            );
            let service = watchdog.count(TowerToHyperService::new(self.router.clone()));
            let mut connection_builder = builder.clone();
            connection_builder.http1().timer(timer);
            let connection = connection_builder
                .serve_connection_with_upgrades(TokioIo::new(stream), service)
                .into_owned();
            let stopping = stopping.clone();
            let grace = self.header_read_timeout;
            tokio::spawn(async move {
                let _permit = permit;
                serve(connection, &watchdog, stopping, grace).await;
            });
        }
        drop(self.listener);
        drop(stopping);
        // Sent whether or not a connection is open; its receivers all gone is the end.
        let _ = stop.send(true);
        stop.closed().await;
        tracing::info!("stopped");
        Ok(())
    }
}

/// Drives one connection to its end. It is shut down gracefully when the server stops or
/// when the watchdog finds it idle (HTTP/2); after that it is dropped once no request has been
/// in progress on it for `grace`.
async fn serve<C>(
    connection: C,
    watchdog: &Watchdog,
    mut stopping: broadcast::Receiver<bool>,
    grace: Duration,
) where
    C: GracefulConnection,
    C::Error: std::fmt::Display,
{
    let mut connection = pin!(connection);
    let why = tokio::select! {
        ended = connection.as_mut() => {
            if let Err(e) = ended {
                tracing::debug!(error = %e, "connection ended with an error");
            }
            return;
        }
        () = watchdog.idle() => "idle",
        _ = stopping.wait_for(|stop| *stop) => "server stopping",
    };
    tracing::debug!(reason = why, "shutting the connection down");
    connection.as_mut().graceful_shutdown();
    tokio::select! {
        ended = connection.as_mut() => {
            if let Err(e) = ended {
                tracing::debug!(error = %e, "connection ended with an error");
            }
        }
        () = watchdog.quiet_for(grace) => {
            tracing::debug!("connection still open after its grace period: dropped");
        }
    }
}

/// Completes on Ctrl-C or (on Unix) SIGTERM.
pub async fn shutdown_signal() {
    let ctrl_c = async {
        if let Err(e) = tokio::signal::ctrl_c().await {
            tracing::error!(error = %e, "cannot listen for Ctrl-C");
            std::future::pending::<()>().await;
        }
    };
    #[cfg(unix)]
    let terminate = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut signal) => {
                signal.recv().await;
            }
            Err(e) => {
                tracing::error!(error = %e, "cannot listen for SIGTERM");
                std::future::pending::<()>().await;
            }
        }
    };
    #[cfg(not(unix))]
    let terminate = std::future::pending::<()>();
    tokio::select! {
        () = ctrl_c => tracing::info!("Ctrl-C received, finishing requests in flight"),
        () = terminate => tracing::info!("SIGTERM received, finishing requests in flight"),
    }
}
