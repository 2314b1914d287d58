//! Shared by the timing examples (included with `#[path]`; not an example itself).

/// Minor page faults of this process so far.
pub fn minor_faults() -> i64 {
    #[cfg(target_os = "linux")]
    {
        let mut u = std::mem::MaybeUninit::<libc::rusage>::zeroed();
        // SAFETY: getrusage writes one rusage into the zeroed buffer it is given.
        unsafe {
            libc::getrusage(libc::RUSAGE_SELF, u.as_mut_ptr());
            u.assume_init().ru_minflt
        }
    }
    #[cfg(not(target_os = "linux"))]
    0
}
