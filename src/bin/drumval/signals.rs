//! Stopping cleanly: SIGINT, SIGTERM and SIGHUP are taken by a thread of
//! their own, which removes the temporary files and directories being
//! written ([`drumval::output::remove_pending`]) and exits with 128 plus
//! the signal's number (130 for Ctrl-C, 143 for `kill`), as a shell
//! reports a process the signal ended. A signal the process was started
//! with ignored (a job run in the background) stays ignored.

/// Route the stopping signals to the cleaning thread. Called first in
/// `main`, before any other thread starts, so that every thread inherits
/// the blocked mask and the signals reach only that one.
#[cfg(unix)]
pub fn stop_cleanly() {
    // SAFETY: the set is initialised by `sigemptyset` before use; the
    // calls only read and change this process's signal state, and the
    // thread below is the only one that waits on the set.
    unsafe {
        let mut set: libc::sigset_t = std::mem::zeroed();
        libc::sigemptyset(&mut set);
        for sig in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
            let mut was: libc::sigaction = std::mem::zeroed();
            let ignored = libc::sigaction(sig, std::ptr::null(), &mut was) == 0
                && was.sa_sigaction == libc::SIG_IGN;
            if !ignored {
                libc::sigaddset(&mut set, sig);
            }
        }
        if libc::pthread_sigmask(libc::SIG_BLOCK, &set, std::ptr::null_mut()) != 0 {
            return;
        }
        let waiter = std::thread::Builder::new()
            .name("signals".into())
            .stack_size(64 << 10);
        let spawned = waiter.spawn(move || {
            let mut sig = 0;
            if libc::sigwait(&set, &mut sig) == 0 {
                drumval::output::remove_pending();
                std::process::exit(128 + sig);
            }
        });
        if spawned.is_err() {
            libc::pthread_sigmask(libc::SIG_UNBLOCK, &set, std::ptr::null_mut());
        }
    }
}

/// Elsewhere the signals keep their default action.
#[cfg(not(unix))]
pub fn stop_cleanly() {}
