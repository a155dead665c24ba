//! The C allocator's setting for the long-running commands (`serve`, `batch`).
//!
//! glibc's malloc serves a block above its mmap threshold (128 KiB) with a mapping of its own,
//! returned to the system when freed; but each time such a block is freed it raises the
//! threshold to that block's size (up to 32 MiB), after which answers of 65,536 samples
//! (2.6 MB) come from the per-thread heap arenas, which keep what they once held. A fixed
//! threshold turns that adjustment off. `scripts/attack-test.sh 10` (four streams of
//! 65,536-sample lines), medians of three runs: peak RSS 88 MiB and 66 MiB three seconds after
//! with glibc's default, against 75 and 46 MiB with the threshold fixed (`docs/hardening.md`). glibc reads its tunables only when a
//! process starts, so the command re-executes itself once with
//! `GLIBC_TUNABLES=glibc.malloc.mmap_threshold=131072` (added to any tunables already set;
//! an explicit `glibc.malloc.mmap_threshold` is left as it is).

/// The tunable set, and the name the environment gives it.
const TUNABLE: &str = "glibc.malloc.mmap_threshold=131072";
const TUNABLES: &str = "GLIBC_TUNABLES";

/// The value `GLIBC_TUNABLES` should have, if it is not already set to fix the threshold.
fn tunables_wanted(current: Option<&str>) -> Option<String> {
    match current {
        Some(t) if t.contains("glibc.malloc.mmap_threshold") => None,
        Some(t) if !t.is_empty() => Some(format!("{t}:{TUNABLE}")),
        _ => Some(TUNABLE.to_owned()),
    }
}

/// Re-executes this program with the fixed mmap threshold, unless it already runs with one (or
/// is not linked against glibc). Returns only if it does not re-execute (or cannot: then it
/// says so on stderr and the command goes on with glibc's defaults).
pub fn with_fixed_mmap_threshold() {
    if !cfg!(all(target_os = "linux", target_env = "gnu")) {
        return;
    }
    let current = std::env::var(TUNABLES).ok();
    let Some(tunables) = tunables_wanted(current.as_deref()) else {
        return;
    };
    #[cfg(unix)]
    {
        use std::os::unix::process::CommandExt;
        let Ok(exe) = std::env::current_exe() else {
            return;
        };
        let mut args = std::env::args_os();
        let mut command = std::process::Command::new(exe);
        if let Some(arg0) = args.next() {
            command.arg0(arg0);
        }
        let error = command.args(args).env(TUNABLES, tunables).exec();
        eprintln!("head-impact: cannot re-execute with {TUNABLES}={TUNABLE} ({error}); going on without it");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_threshold_is_added_once_and_an_explicit_one_is_kept() {
        assert_eq!(tunables_wanted(None).as_deref(), Some(TUNABLE));
        assert_eq!(tunables_wanted(Some("")).as_deref(), Some(TUNABLE));
        assert_eq!(
            tunables_wanted(Some("glibc.malloc.arena_max=2")).as_deref(),
            Some("glibc.malloc.arena_max=2:glibc.malloc.mmap_threshold=131072")
        );
        assert_eq!(tunables_wanted(Some(TUNABLE)), None);
        assert_eq!(
            tunables_wanted(Some("glibc.malloc.mmap_threshold=1048576")),
            None
        );
    }
}
