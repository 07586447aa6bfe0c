//! Helpers shared by the integration tests (`mod common;`).

pub mod layout;
pub mod reference_plant;

/// Runs the jobs on two threads (the machine has two cores), keeping their order.
#[allow(dead_code)]
pub fn run_all<J: Send + Sync, R: Send>(jobs: &[J], f: impl Fn(&J) -> R + Sync) -> Vec<R> {
    let half = jobs.len().div_ceil(2);
    std::thread::scope(|s| {
        let (a, b) = jobs.split_at(half);
        let ha = s.spawn(|| a.iter().map(&f).collect::<Vec<_>>());
        let hb = s.spawn(|| b.iter().map(&f).collect::<Vec<_>>());
        let mut out = ha.join().expect("thread");
        out.extend(hb.join().expect("thread"));
        out
    })
}
