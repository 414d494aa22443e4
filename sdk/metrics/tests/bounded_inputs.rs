//! Long inputs stay within bounded memory and time: ROUGE-L's LCS does not keep the quadratic
//! table, and DTW refuses sequences past its limit before computing anything.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use signbot_metrics::motion::{dtw, dtw_jpe, KeypointSeq, MAX_DTW_CELLS};
use signbot_metrics::text::{rouge_l, RougeConvention, MAX_LCS_CELLS};
use signbot_metrics::MetricsError;

/// Counts the bytes live and their peak.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);
/// Tests measuring the peak run one at a time.
static SERIAL: Mutex<()> = Mutex::new(());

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
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// The peak of bytes allocated while `f` runs, above what was live before.
fn peak_during<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let before = LIVE.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    let out = f();
    (out, PEAK.load(Ordering::Relaxed).saturating_sub(before))
}

fn words(n: usize, seed: u64) -> String {
    let mut state = seed;
    (0..n)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            ["a", "b", "c", "d", "e"][(state % 5) as usize]
        })
        .collect::<Vec<_>>()
        .join(" ")
}

#[test]
fn slrt_rouge_l_of_a_long_sentence_pair_does_not_keep_the_quadratic_table() {
    let _serial = SERIAL.lock().unwrap();
    // 3,000 words each: the full LCS table is 3001² × 8 bytes = 72 MB.
    let (hyp, reference) = (words(3_000, 7), words(3_000, 11));
    let (score, peak) = peak_during(|| rouge_l(&[&hyp], &[&reference], RougeConvention::Pltrdy));
    let score = score.unwrap();
    assert!(score.f > 0.0 && score.f <= 100.0, "{score:?}");
    assert!(
        peak < 8 << 20,
        "ROUGE-L (slrt) of 3,000 words peaked at {peak} bytes"
    );
}

#[test]
fn dtw_past_the_frame_pair_limit_is_refused_before_computing() {
    let _serial = SERIAL.lock().unwrap();
    let side = (MAX_DTW_CELLS as f64).sqrt() as usize + 1;
    let mut calls = 0usize;
    let err = dtw(side, side, |_, _| {
        calls += 1;
        0.0
    })
    .unwrap_err();
    assert!(
        matches!(err, MetricsError::TooLong { pred_frames, ref_frames }
            if pred_frames == side && ref_frames == side),
        "{err:?}"
    );
    assert_eq!(calls, 0, "no cost evaluated");
    let message = err.to_string();
    assert!(
        message.contains("frame pairs") && message.contains(&MAX_DTW_CELLS.to_string()),
        "{message}"
    );

    // Keypoint sequences too: refused before the n × m cost table is allocated.
    let frames = |n: usize| {
        KeypointSeq::from_frames(&vec![vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]; n]).unwrap()
    };
    let (pred, reference) = (frames(side), frames(side));
    let (result, peak) = peak_during(|| dtw_jpe(&pred, &reference, 0, None));
    assert!(
        matches!(result, Err(MetricsError::TooLong { .. })),
        "{result:?}"
    );
    assert!(
        peak < 1 << 20,
        "DTW-JPE allocated {peak} bytes before refusing"
    );
}

#[test]
fn rouge_l_of_a_sentence_pair_past_the_lcs_limit_is_refused_before_computing() {
    // 40,000 × 30,000 words: 1.2·10^9 word pairs, minutes of LCS unoptimized.
    let (hyp, reference) = (words(40_000, 3), words(30_000, 5));
    for convention in RougeConvention::ALL {
        let started = std::time::Instant::now();
        let err = rouge_l(&[&hyp], &[&reference], convention).unwrap_err();
        assert!(
            matches!(err, MetricsError::SentenceTooLong { .. }),
            "{convention:?}: {err:?}"
        );
        assert!(
            err.to_string().contains(&MAX_LCS_CELLS.to_string()),
            "{err}"
        );
        assert!(started.elapsed() < std::time::Duration::from_secs(10));
    }
}
