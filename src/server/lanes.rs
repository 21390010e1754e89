//! The search lanes: word searches run on a fixed set of threads, one per
//! core, each ranking on its own thread alone, taken strictly in arrival
//! order.
//!
//! Why: with every search on its own blocking thread, splitting its ranking
//! across one shared rayon pool, 8 clients at 10^6 candidates measure p50
//! 9.4-10.1 ms but p99 42-44 ms: which search runs next is left to the OS
//! scheduler and the work stealer, and the slowest requests are not the
//! dearest queries (every one of the 16 bench queries has a median of 6-10 ms
//! and a maximum of 20-52 ms). Splitting one search
//! across cores buys nothing when every core already has a search. So a
//! search waits in one first-in first-out queue, and a lane ranks it on one
//! thread: its latency is the searches ahead of it plus its own.
//!
//! Each lane is the one worker of its own rayon pool, so the ranking's
//! `rayon::join` and parallel iterators run inline on it instead of reaching
//! for the other lanes' cores, and a lane waiting on its own search's join
//! never picks up another search (in one shared pool a worker waiting for a
//! stolen half may start a newer search and finish it first). A search that
//! is alone in the server (nothing queued, no other lane busy) runs on a
//! pool of one thread per lane instead: a lone user gets every core (at
//! 10^6 candidates one search takes 2.8 ms on one thread, 1.7 ms on two).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};

/// One queued piece of work.
type Job = Box<dyn FnOnce() + Send + 'static>;

/// Why a lane did not give an answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LaneError {
    /// The queue already holds its limit of waiting searches.
    Full,
    /// The work panicked (the lane goes on).
    Panicked,
    /// The lanes are gone (the server is stopping).
    Closed,
}

/// A fixed set of lanes over one first-in first-out queue.
#[derive(Debug)]
pub struct Lanes {
    sender: Mutex<Option<mpsc::Sender<Job>>>,
    /// Searches queued or running.
    in_flight: Arc<AtomicUsize>,
    /// Most searches queued or running; one more is refused ([`LaneError::Full`]).
    capacity: usize,
    /// Kept so the pools live as long as the lanes (each runs one loop job).
    _pools: Vec<rayon::ThreadPool>,
    lanes: usize,
}

impl Lanes {
    /// `lanes` lanes (at least one) that hold at most `capacity` searches
    /// queued or running. Fails only when the OS refuses a thread.
    pub fn new(lanes: usize, capacity: usize) -> std::io::Result<Self> {
        let lanes = lanes.max(1);
        let (tx, rx) = mpsc::channel::<Job>();
        let rx = Arc::new(Mutex::new(rx));
        let in_flight = Arc::new(AtomicUsize::new(0));
        let wide = Arc::new(
            rayon::ThreadPoolBuilder::new()
                .num_threads(lanes)
                .thread_name(|k| format!("buyofu-search-wide-{k}"))
                .build()
                .map_err(std::io::Error::other)?,
        );
        let mut pools = Vec::with_capacity(lanes);
        for k in 0..lanes {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .thread_name(move |_| format!("buyofu-search-{k}"))
                .build()
                .map_err(std::io::Error::other)?;
            let (rx, in_flight, wide) =
                (Arc::clone(&rx), Arc::clone(&in_flight), Arc::clone(&wide));
            pool.spawn(move || {
                loop {
                    // The lock is held only while taking one job: the channel
                    // hands jobs out in the order they were sent.
                    let job = match rx.lock() {
                        Ok(r) => r.recv(),
                        Err(p) => p.into_inner().recv(),
                    };
                    match job {
                        // Alone in the server (nothing queued, no other lane
                        // busy): the search may use every core.
                        Ok(job) if in_flight.load(Ordering::Acquire) <= 1 => wide.install(job),
                        Ok(job) => job(),
                        Err(_) => return,
                    }
                }
            });
            pools.push(pool);
        }
        Ok(Lanes {
            sender: Mutex::new(Some(tx)),
            in_flight,
            capacity: capacity.max(1),
            _pools: pools,
            lanes,
        })
    }

    /// How many lanes there are.
    pub fn lanes(&self) -> usize {
        self.lanes
    }

    /// Searches queued or running now.
    pub fn in_flight(&self) -> usize {
        self.in_flight.load(Ordering::Relaxed)
    }

    /// Queues `work` behind every search queued before it and waits for its
    /// result. A panic in `work` is [`LaneError::Panicked`]; the lane goes on.
    pub async fn run<T: Send + 'static>(
        &self,
        work: impl FnOnce() -> T + Send + 'static,
    ) -> Result<T, LaneError> {
        let (tx, rx) = tokio::sync::oneshot::channel();
        self.submit(move || {
            // The requester may have given up (time limit): nothing to tell.
            let _ = tx.send(catch_unwind(AssertUnwindSafe(work)));
        })?;
        match rx.await {
            Ok(Ok(v)) => Ok(v),
            Ok(Err(_)) => Err(LaneError::Panicked),
            Err(_) => Err(LaneError::Closed),
        }
    }

    /// Queues `job`; the in-flight count drops when it has run (or panicked).
    fn submit(&self, job: impl FnOnce() + Send + 'static) -> Result<(), LaneError> {
        let before = self.in_flight.fetch_add(1, Ordering::AcqRel);
        if before >= self.capacity {
            self.in_flight.fetch_sub(1, Ordering::AcqRel);
            return Err(LaneError::Full);
        }
        let count = Arc::clone(&self.in_flight);
        let job: Job = Box::new(move || {
            // Decrements even when `job` unwinds.
            struct Done(Arc<AtomicUsize>);
            impl Drop for Done {
                fn drop(&mut self) {
                    self.0.fetch_sub(1, Ordering::AcqRel);
                }
            }
            let _done = Done(count);
            // `run` catches the work's own panics; this keeps the lane alive
            // whatever a job does.
            let _ = catch_unwind(AssertUnwindSafe(job));
        });
        let sent = match self.sender.lock() {
            Ok(s) => s.as_ref().map(|s| s.send(job).is_ok()),
            Err(p) => p.into_inner().as_ref().map(|s| s.send(job).is_ok()),
        };
        if sent == Some(true) {
            Ok(())
        } else {
            self.in_flight.fetch_sub(1, Ordering::AcqRel);
            Err(LaneError::Closed)
        }
    }
}

impl Drop for Lanes {
    fn drop(&mut self) {
        // Closing the channel ends every lane's loop once the queue is empty.
        if let Ok(mut s) = self.sender.lock() {
            s.take();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Waits (at most 5 s) until no search is in flight: a job's count drops
    /// just after its answer is sent.
    fn settled(lanes: &Lanes) -> usize {
        for _ in 0..500 {
            if lanes.in_flight() == 0 {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        lanes.in_flight()
    }

    fn block_on<F: std::future::Future>(f: F) -> F::Output {
        tokio::runtime::Builder::new_current_thread()
            .build()
            .expect("runtime")
            .block_on(f)
    }

    #[test]
    fn one_lane_runs_work_in_arrival_order() {
        let lanes = Lanes::new(1, 64).expect("lanes");
        let order = Arc::new(Mutex::new(Vec::new()));
        // Hold the lane so every job below is queued before any runs.
        let (hold_tx, hold_rx) = mpsc::channel::<()>();
        let gate = lanes.submit(move || {
            let _ = hold_rx.recv();
        });
        assert!(gate.is_ok());
        for i in 0..20 {
            let order = Arc::clone(&order);
            assert!(
                lanes
                    .submit(move || order.lock().expect("order").push(i))
                    .is_ok()
            );
        }
        assert_eq!(lanes.in_flight(), 21);
        hold_tx.send(()).expect("release");
        // The last one queued runs after all of them.
        assert_eq!(block_on(lanes.run(|| ())), Ok(()));
        assert_eq!(*order.lock().expect("order"), (0..20).collect::<Vec<_>>());
        assert_eq!(settled(&lanes), 0);
    }

    #[test]
    fn a_panic_is_an_error_and_the_lane_goes_on() {
        let lanes = Lanes::new(1, 4).expect("lanes");
        let r: Result<(), _> = block_on(lanes.run(|| panic!("a failing search")));
        assert_eq!(r, Err(LaneError::Panicked));
        assert_eq!(block_on(lanes.run(|| 7)), Ok(7));
        assert_eq!(settled(&lanes), 0);
    }

    #[test]
    fn a_full_queue_refuses_more() {
        let lanes = Lanes::new(1, 2).expect("lanes");
        let (hold_tx, hold_rx) = mpsc::channel::<()>();
        assert!(
            lanes
                .submit(move || {
                    let _ = hold_rx.recv();
                })
                .is_ok()
        );
        assert!(lanes.submit(|| ()).is_ok());
        assert_eq!(lanes.submit(|| ()), Err(LaneError::Full));
        hold_tx.send(()).expect("release");
        assert_eq!(settled(&lanes), 0);
        assert_eq!(block_on(lanes.run(|| 1)), Ok(1));
    }

    #[test]
    fn a_search_alone_uses_every_lane_and_one_among_others_its_own() {
        let lanes = Lanes::new(2, 8).expect("lanes");
        assert_eq!(lanes.lanes(), 2);
        // Alone in the server: the wide pool, one thread per lane.
        assert_eq!(block_on(lanes.run(rayon::current_num_threads)), Ok(2));
        // With another search running: its lane's thread alone.
        let (hold_tx, hold_rx) = mpsc::channel::<()>();
        let (started_tx, started_rx) = mpsc::channel::<()>();
        assert!(
            lanes
                .submit(move || {
                    let _ = started_tx.send(());
                    let _ = hold_rx.recv();
                })
                .is_ok()
        );
        started_rx.recv().expect("the first search started");
        assert_eq!(block_on(lanes.run(rayon::current_num_threads)), Ok(1));
        hold_tx.send(()).expect("release");
        assert_eq!(settled(&lanes), 0);
    }
}
