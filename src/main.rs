//! `head-impact`: the service (default), a one-shot solver, the OpenAPI document and a
//! health probe for container healthchecks.
#![forbid(unsafe_code)]

mod cli;

use clap::{Parser, Subcommand};
use head_impact::api::{self, Application};
use head_impact::config::Settings;
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

#[derive(Parser)]
#[command(version, about)]
struct Cli {
    /// TOML file overriding config/default.toml (environment variables
    /// HEAD_IMPACT_<SECTION>__<KEY> override both).
    #[arg(long, global = true, value_name = "FILE")]
    config: Option<PathBuf>,
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Serve the HTTP API (the default when no subcommand is given).
    Serve,
    /// Solve one request (JSON file, or - for stdin); print the exact body POST /impact
    /// answers. Invalid input or a solver refusal: the problem JSON on stderr, exit status 2.
    Solve {
        /// Request JSON file, or - for standard input.
        file: PathBuf,
    },
    /// Solve a batch streamed as ndjson (one POST /impact body a line, from FILE or - for
    /// stdin) on every core, without a server: one answer line a request on stdout, as
    /// POST /impact/batch streams it. Exit 0 when every line was answered (problems included),
    /// 1 on an I/O error, 2 when FILE cannot be opened.
    Batch {
        /// ndjson file of requests, or - for standard input.
        #[arg(default_value = "-")]
        file: PathBuf,
    },
    /// Solve a parameter study: each row of a CSV table (FILE, or - for stdin) is an /impact
    /// scenario, its header naming field paths (impactor.velocity, contact.gamma, ...) set over
    /// the base request; write the table of inputs and figures (peak_force, contact_duration,
    /// impulse, hic15, hic36, the AIS risks, ..., warnings, problem), as POST /impact/study
    /// answers it, in the order of the rows. A bad row is answered in its `problem` column. Exit
    /// 0 when every row was answered, 1 on an I/O error, 2 when a file cannot be opened or the
    /// table's header or the base is refused (the problem JSON on stderr).
    Study {
        /// CSV table of scenarios, or - for standard input.
        file: PathBuf,
        /// JSON file of the base request (a POST /impact body, possibly partial) the rows are
        /// set into.
        #[arg(long, value_name = "FILE")]
        base: Option<PathBuf>,
        /// Where the results go (default: standard output).
        #[arg(short, long, value_name = "FILE")]
        output: Option<PathBuf>,
    },
    /// Fit contact fields to a measured pulse (a POST /fit body from FILE, or - for stdin);
    /// print the exact body POST /fit answers. Invalid input or a solver refusal: the problem
    /// JSON on stderr, exit status 2.
    Fit {
        /// Request JSON file, or - for standard input.
        file: PathBuf,
        /// CSV file (`time,force[,sigma]`) that replaces the request's `measured`.
        #[arg(long, value_name = "FILE")]
        csv: Option<PathBuf>,
    },
    /// Print the OpenAPI 3.1 document (the content of openapi/openapi.json).
    Openapi,
    /// Exit 0 if GET /health on the configured (or given) address answers 200, else 1.
    HealthCheck {
        /// Address to probe; default server.bind (0.0.0.0 / :: are probed on loopback).
        #[arg(long, value_name = "HOST:PORT")]
        addr: Option<SocketAddr>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command.unwrap_or(Command::Serve) {
        Command::Openapi => match settings(cli.config.as_deref()) {
            Ok(s) => {
                print_bytes(api::openapi::document_json(&s.request_limits()).as_bytes());
                ExitCode::SUCCESS
            }
            Err(code) => code,
        },
        Command::Serve => match settings(cli.config.as_deref()) {
            Ok(s) => {
                cli::allocator::with_fixed_mmap_threshold();
                serve(&s)
            }
            Err(code) => code,
        },
        Command::Solve { file } => match settings(cli.config.as_deref()) {
            Ok(s) => solve(&s, &file),
            Err(code) => code,
        },
        Command::Batch { file } => match settings(cli.config.as_deref()) {
            Ok(s) => {
                cli::allocator::with_fixed_mmap_threshold();
                cli::batch::run(&s, &file)
            }
            Err(code) => code,
        },
        Command::Study { file, base, output } => match settings(cli.config.as_deref()) {
            Ok(s) => {
                cli::allocator::with_fixed_mmap_threshold();
                cli::study::run(&s, &file, base.as_deref(), output.as_deref())
            }
            Err(code) => code,
        },
        Command::Fit { file, csv } => match settings(cli.config.as_deref()) {
            Ok(s) => cli::fit::run(&s, &file, csv.as_deref()),
            Err(code) => code,
        },
        Command::HealthCheck { addr } => match settings(cli.config.as_deref()) {
            Ok(s) => health_check(addr.unwrap_or(s.server.bind)),
            Err(code) => code,
        },
    }
}

fn settings(file: Option<&Path>) -> Result<Settings, ExitCode> {
    Settings::from_env(file).map_err(|e| {
        eprintln!("head-impact: {e}");
        ExitCode::FAILURE
    })
}

fn print_bytes(bytes: &[u8]) {
    let mut out = std::io::stdout().lock();
    // A closed pipe (`| head`) is not an error worth a panic.
    let _ = out.write_all(bytes).and_then(|()| out.flush());
}

fn serve(settings: &Settings) -> ExitCode {
    // Held until the process ends: dropping it flushes the buffered log lines.
    let _log = match head_impact::telemetry::init_tracing(&settings.log) {
        Ok(guard) => guard,
        Err(e) => {
            eprintln!("head-impact: {e}");
            return ExitCode::FAILURE;
        }
    };
    let runtime = match cli::runtime(settings.blocking_threads()) {
        Ok(rt) => rt,
        Err(code) => return code,
    };
    runtime.block_on(async {
        // A start-up failure (port in use, no permission) is one line on stderr, nothing more.
        let app = match Application::build(settings).await {
            Ok(app) => app,
            Err(e) => {
                eprintln!(
                    "head-impact: cannot listen on {}: {e}",
                    settings.server.bind
                );
                return ExitCode::FAILURE;
            }
        };
        match app.run_until_stopped().await {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                tracing::error!(error = %e, "server failed");
                eprintln!("head-impact: server failed: {e}");
                ExitCode::FAILURE
            }
        }
    })
}

fn solve(settings: &Settings, file: &Path) -> ExitCode {
    let body = if file == Path::new("-") {
        let mut buf = Vec::new();
        std::io::stdin().read_to_end(&mut buf).map(|_| buf)
    } else {
        std::fs::read(file)
    };
    let body = match body {
        Ok(b) => b,
        Err(e) => {
            eprintln!("head-impact: cannot read {}: {e}", file.display());
            return ExitCode::FAILURE;
        }
    };
    let contract = head_impact::contract::Contract::new(settings.request_limits());
    match head_impact::service::impact::solve_body(&body, &contract) {
        Ok(answer) => {
            print_bytes(&answer);
            ExitCode::SUCCESS
        }
        Err(problem) => {
            let mut err = std::io::stderr().lock();
            let _ = err.write_all(&problem.to_json()).and_then(|()| err.flush());
            ExitCode::from(2)
        }
    }
}

fn health_check(mut addr: SocketAddr) -> ExitCode {
    if addr.ip().is_unspecified() {
        addr.set_ip(match addr {
            SocketAddr::V4(_) => std::net::Ipv4Addr::LOCALHOST.into(),
            SocketAddr::V6(_) => std::net::Ipv6Addr::LOCALHOST.into(),
        });
    }
    let probe = || -> std::io::Result<bool> {
        let timeout = Duration::from_secs(3);
        let mut stream = TcpStream::connect_timeout(&addr, timeout)?;
        stream.set_read_timeout(Some(timeout))?;
        stream.set_write_timeout(Some(timeout))?;
        write!(
            stream,
            "GET /health HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
        )?;
        let mut answer = String::new();
        stream.read_to_string(&mut answer)?;
        Ok(answer.starts_with("HTTP/1.1 200"))
    };
    match probe() {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => {
            eprintln!("head-impact: GET http://{addr}/health did not answer 200");
            ExitCode::FAILURE
        }
        Err(e) => {
            eprintln!("head-impact: GET http://{addr}/health failed: {e}");
            ExitCode::FAILURE
        }
    }
}
