//! What the benchmarks share: the frame count, from `FRAMES` (default 20).

/// `FRAMES=N` in the environment, else 20.
pub fn from_env() -> usize {
    std::env::var("FRAMES")
        .ok()
        .and_then(|f| f.parse().ok())
        .unwrap_or(20)
}
