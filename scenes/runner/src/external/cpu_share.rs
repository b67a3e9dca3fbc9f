//! Sharing a machine with the robots' processes: the world steps on the first core it may
//! use at nice 10, and its socket's thread keeps to the others. Otherwise a robot waking
//! for its tick, or a packet arriving, can wait behind the world's frame until the
//! scheduler's next tick (4 ms at 250 Hz). In the lab the robots have computers of their
//! own; under other load the world may fall behind the wall clock.

/// The calling thread to the first allowed core, at nice 10.
pub fn step_on_the_first_core() {
    set_cores(|first, c| c == first);
    // SAFETY: on Linux, PRIO_PROCESS with id 0 is the calling thread alone; a refusal
    // leaves its priority as it was.
    #[cfg(target_os = "linux")]
    unsafe {
        libc::setpriority(libc::PRIO_PROCESS, 0, 10);
    }
}

/// The calling thread to every allowed core but the first.
pub fn keep_off_the_first_core() {
    set_cores(|first, c| c != first);
}

/// Restricts the calling thread to the allowed cores `keep(first allowed, core)` picks,
/// when there are at least two.
#[cfg(target_os = "linux")]
fn set_cores(keep: impl Fn(usize, usize) -> bool) {
    // SAFETY: the sets are plain bit arrays, zeroed before use; id 0 is the calling
    // thread. A refusal leaves it on the cores it had.
    unsafe {
        let size = std::mem::size_of::<libc::cpu_set_t>();
        let mut allowed: libc::cpu_set_t = std::mem::zeroed();
        if libc::sched_getaffinity(0, size, &mut allowed) != 0 || libc::CPU_COUNT(&allowed) < 2 {
            return;
        }
        let cores: Vec<usize> = (0..libc::CPU_SETSIZE as usize)
            .filter(|&c| libc::CPU_ISSET(c, &allowed))
            .collect();
        let mut chosen: libc::cpu_set_t = std::mem::zeroed();
        for &c in cores.iter().filter(|&&c| keep(cores[0], c)) {
            libc::CPU_SET(c, &mut chosen);
        }
        libc::sched_setaffinity(0, size, &chosen);
    }
}

#[cfg(not(target_os = "linux"))]
fn set_cores(_keep: impl Fn(usize, usize) -> bool) {}
