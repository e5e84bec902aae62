//! Wall and thread-CPU timing for the benchmarks' printed lines (criterion measures wall time
//! only; on a shared, loaded machine the calling thread's CPU time is the better estimate of
//! the one-core cost).

use std::time::Instant;

/// CPU time consumed by the calling thread (user + system), ms (`CLOCK_THREAD_CPUTIME_ID`).
pub fn thread_cpu_ms() -> f64 {
    let ts = rustix::time::clock_gettime(rustix::time::ClockId::ThreadCPUTime);
    ts.tv_sec as f64 * 1e3 + ts.tv_nsec as f64 * 1e-6
}

/// The medians over `runs` (≥ 1) calls of `f`: (wall ms, thread CPU ms). Every benchmarked
/// function runs on the calling thread alone, so its CPU time is the time it would take on an
/// idle core.
pub fn median_ms(mut f: impl FnMut(), runs: usize) -> (f64, f64) {
    let runs = runs.max(1);
    let (mut wall, mut cpu): (Vec<f64>, Vec<f64>) = (0..runs)
        .map(|_| {
            let (t, c) = (Instant::now(), thread_cpu_ms());
            f();
            (t.elapsed().as_secs_f64() * 1e3, thread_cpu_ms() - c)
        })
        .unzip();
    wall.sort_by(f64::total_cmp);
    cpu.sort_by(f64::total_cmp);
    (wall[runs / 2], cpu[runs / 2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_reports_the_calling_threads_cpu_time() {
        // Each call spins until this thread has used 20 ms of CPU (not of wall time, which a
        // loaded machine stretches): the CPU median is at least that, the wall median at least
        // the CPU one (one thread cannot use more CPU than wall time).
        let mut n = 0u64;
        let (wall, cpu) = median_ms(
            || {
                let c0 = thread_cpu_ms();
                while thread_cpu_ms() - c0 < 20.0 {
                    n = std::hint::black_box(n.wrapping_add(1));
                }
            },
            3,
        );
        assert!(cpu >= 20.0, "cpu {cpu} ms");
        assert!(wall + 1.0 >= cpu, "cpu {cpu} ms, wall {wall} ms");
    }
}
