//! Every reader keeps to its memory budget (64 x the file's bytes + 64 MiB by
//! default): files whose few bytes claim gigabytes of frames are refused with
//! the file and the limit named, and the reader's peak heap stays under the
//! budget while it refuses them. A counting allocator measures the peak; the
//! tests take one lock so that one test's allocations are not counted in
//! another's peak.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use buyofu::formats::sensors::{Segment, SensorMap, parse_sensors};
use buyofu::formats::{FormatError, Limits, ReadOptions, parse_amc, parse_asf, parse_bvh};

/// The system allocator, counting the bytes live and their peak.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let live = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(live, Ordering::Relaxed);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            // Counted as held at once: the old block and the new one.
            let live = LIVE.fetch_add(new_size, Ordering::Relaxed) + new_size;
            PEAK.fetch_max(live, Ordering::Relaxed);
            LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        }
        p
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// Runs `f`, returning its result and the peak heap bytes above what was live
/// when it started.
fn peak_of<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let base = LIVE.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let out = f();
    (out, PEAK.load(Ordering::Relaxed).saturating_sub(base))
}

const MB: usize = 1 << 20;

/// Asserts `peak` is within `budget` (the frames' memory) plus 64 KiB for
/// the reader's bookkeeping (names, one row, the error message).
#[track_caller]
fn within(peak: usize, budget: usize) {
    eprintln!("peak {peak} bytes, budget {budget} bytes");
    assert!(peak <= budget + (64 << 10), "peak {peak} > budget {budget}");
}

/// Asserts that `r` is a budget refusal naming `file` and the limits, reached
/// with a peak within the budget of an input of `input_bytes` bytes and under
/// 100 MB; returns the message.
#[track_caller]
fn refused_within_budget<T>(
    r: Result<T, FormatError>,
    peak: usize,
    file: &str,
    input_bytes: usize,
) -> String {
    let Err(e) = r else {
        panic!("{file} read but is over its budget")
    };
    let msg = e.to_string();
    assert!(matches!(e, FormatError::Budget { .. }), "{msg}");
    assert!(msg.starts_with(file), "{msg}");
    assert!(msg.contains("memory_per_input_byte"), "{msg}");
    assert!(msg.contains("bytes of memory"), "{msg}");
    let budget = Limits::default().memory_budget(input_bytes as u64) as usize;
    within(peak, budget);
    assert!(peak < 100 * MB, "peak {} MB", peak / MB);
    msg
}

/// The audit's file: a root with one channel, 4,095 sibling joints with
/// `CHANNELS 0` (no text per frame, 56 bytes of memory each) and 48,000 rows
/// of one value: about 259 KB asking for 11 GB of frames.
fn channelless_bvh(joints: usize, rows: usize) -> Vec<u8> {
    let mut s = String::from("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n");
    for k in 0..joints {
        s.push_str(&format!("JOINT j{k}\n{{\nOFFSET 0 0 0\nCHANNELS 0\n}}\n"));
    }
    s.push_str(&format!("}}\nMOTION\nFrames: {rows}\nFrame Time: 0.01\n"));
    for _ in 0..rows {
        s.push_str("0\n");
    }
    s.into_bytes()
}

#[test]
fn bvh_with_4095_channelless_joints_and_48000_rows_is_refused_within_budget() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let bytes = channelless_bvh(4095, 48_000);
    assert!((200_000..300_000).contains(&bytes.len()), "{}", bytes.len());
    let (r, peak) = peak_of(|| parse_bvh(&bytes, "wide.bvh", &ReadOptions::default()));
    let e = refused_within_budget(r, peak, "wide.bvh", bytes.len());
    assert!(e.contains("48000 frames of 4096 joints"), "{e}");
}

#[test]
fn bvh_with_channelless_joints_within_budget_reads() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    // 4,096 joints x 200 frames x 56 bytes = 46 MB, under 64 MiB + 64 x the bytes.
    let bytes = channelless_bvh(4095, 200);
    let t = parse_bvh(&bytes, "wide.bvh", &ReadOptions::default()).unwrap();
    assert_eq!((t.motion.n_frames, t.motion.n_joints), (200, 4096));
    // The same file under a smaller budget is refused at the row that passes it.
    let opts = ReadOptions {
        limits: Limits {
            memory_base_bytes: 1 << 20,
            ..Limits::default()
        },
        ..ReadOptions::default()
    };
    let e = parse_bvh(&bytes, "wide.bvh", &opts).unwrap_err();
    assert!(matches!(e, FormatError::Budget { .. }), "{e}");
}

/// An ASF of `bones` sibling bones (each a leaf, so each with an end site).
fn wide_asf(bones: usize) -> String {
    let mut s = String::from(
        ":version 1.10\n:name W\n:units\n  mass 1.0\n  length 1\n  angle deg\n:root\n   order TX TY TZ RX RY RZ\n   axis XYZ\n   position 0 0 0\n   orientation 0 0 0\n:bonedata\n",
    );
    for k in 0..bones {
        s.push_str(&format!(
            "  begin\n     id {k}\n     name b{k}\n     direction 0 1 0\n     length 1\n     axis 0 0 0 XYZ\n     dof rx ry rz\n     limits (-180.0 180.0)\n            (-180.0 180.0)\n            (-180.0 180.0)\n  end\n"
        ));
    }
    s.push_str(":hierarchy\n  begin\n    root");
    for k in 0..bones {
        s.push_str(&format!(" b{k}"));
    }
    s.push_str("\n  end\n");
    s
}

#[test]
fn amc_of_bare_frame_numbers_with_a_large_asf_is_refused_within_budget() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let asf_text = wide_asf(2000);
    assert!(asf_text.len() > 300_000, "{}", asf_text.len());
    let asf = parse_asf(asf_text.as_bytes(), "wide.asf", &ReadOptions::default()).unwrap();
    // 10,000 bare frame numbers: about 49 KB.
    let mut amc = String::from(":FULLY-SPECIFIED\n:DEGREES\n");
    for f in 1..=10_000 {
        amc.push_str(&format!("{f}\n"));
    }
    assert!((40_000..60_000).contains(&amc.len()), "{}", amc.len());
    let (r, peak) =
        peak_of(|| parse_amc(amc.as_bytes(), "bare.amc", &asf, &ReadOptions::default()));
    let e = refused_within_budget(r, peak, "bare.amc", amc.len());
    assert!(e.contains("10000 frames of 4001 joints"), "{e}");
}

#[test]
fn sensor_file_of_frames_each_followed_by_a_100_frame_gap_is_refused_within_budget() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let mut text = String::from(
        "# buyofu sensors 1\n# fps: 30\n# units: m\n# euler: ZYX deg\nframe\tsensor\tx\ty\tz\tazimuth\televation\troll\n",
    );
    // Every 101st frame present: 100 interpolated frames (84 KB) per 15 rows
    // (about 300 bytes).
    for k in 0..3000u64 {
        for seg in Segment::ALL {
            text.push_str(&format!("{}\t{}\t0\t1\t0\t0\t0\t0\n", k * 101, seg.name()));
        }
    }
    let (r, peak) = peak_of(|| {
        parse_sensors(
            text.as_bytes(),
            "gaps.tsv",
            &SensorMap::default(),
            &ReadOptions::default(),
        )
    });
    let e = refused_within_budget(r, peak, "gaps.tsv", text.len());
    assert!(e.contains("frames of 15 sensors"), "{e}");
}
