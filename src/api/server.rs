//! The server: bind, serve until stopped, let requests in flight finish.
//!
//! Connections are served by hyper with a header-read timeout (`server.header_read_timeout_ms`,
//! from a request's first byte), an idle timeout (`server.idle_timeout_ms`, before a request
//! starts; see `super::connection`) and a cap on open connections (`server.max_connections`,
//! kept below the descriptor limit): clients that send nothing, or never finish their headers,
//! are closed and cannot lock everyone out.

use super::connection::watch;
use super::router::app;
use super::state::AppState;
use crate::config::Settings;
use axum::Router;
use hyper_util::rt::{TokioExecutor, TokioIo, TokioTimer};
use hyper_util::server::conn::auto::Builder;
use hyper_util::server::graceful::GracefulShutdown;
use hyper_util::service::TowerToHyperService;
use std::future::Future;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::Semaphore;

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
    max_connections: usize,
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
            max_connections: connection_cap(settings.server.max_connections),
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
        builder.http2().timer(TokioTimer::new());
        let graceful = GracefulShutdown::new();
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
            let service = TowerToHyperService::new(self.router.clone());
            let (stream, timer) = watch(stream, self.header_read_timeout, self.idle_timeout);
            let mut connection_builder = builder.clone();
            connection_builder.http1().timer(timer);
            let connection = connection_builder
                .serve_connection_with_upgrades(TokioIo::new(stream), service)
                .into_owned();
            let connection = graceful.watch(connection);
            tokio::spawn(async move {
                let _permit = permit;
                if let Err(e) = connection.await {
                    tracing::debug!(error = %e, "connection ended with an error");
                }
            });
        }
        drop(self.listener);
        graceful.shutdown().await;
        tracing::info!("stopped");
        Ok(())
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
