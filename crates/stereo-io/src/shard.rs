//! A deterministic slice of a dataset's samples, for splitting one run over the machines of a
//! cluster (`fogbench synth --shard K/N`, `fogbench bench --shard K/N`).
//!
//! Shard `k` of `n` (1-based, as the command line takes it) holds the samples whose position in
//! their dataset (0-based, in the layout's id order) is `k − 1` modulo `n`: the shards of one `n`
//! are disjoint and together hold every sample, whatever the number of threads.

use std::fmt;
use std::str::FromStr;

/// Shard `k` of `n`, with 1 ≤ k ≤ n (see the [module](self) for which samples it holds).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Shard {
    index: usize,
    count: usize,
}

/// Why a shard was refused.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    /// Text that is not of the form `K/N`.
    #[error("shard {0:?} must be I/N")]
    Form(String),
    /// An index `K` that is not a number.
    #[error("bad shard index in {0:?}")]
    Index(String),
    /// A count `N` that is not a number.
    #[error("bad shard count in {0:?}")]
    Count(String),
    /// A shard outside 1 ≤ K ≤ N (the text, or `K/N`).
    #[error("shard {0:?} needs 1 ≤ I ≤ N")]
    Range(String),
}

impl Shard {
    /// Shard `index` of `count` (1-based).
    pub fn new(index: usize, count: usize) -> Result<Self, ShardError> {
        if count == 0 || index == 0 || index > count {
            return Err(ShardError::Range(format!("{index}/{count}")));
        }
        Ok(Shard { index, count })
    }

    /// Which shard this is, 1 ≤ index ≤ [`Shard::count`].
    pub fn index(self) -> usize {
        self.index
    }

    /// How many shards the samples are split into.
    pub fn count(self) -> usize {
        self.count
    }

    /// Whether the sample at 0-based `position` in its dataset belongs to this shard.
    pub fn contains(self, position: usize) -> bool {
        position % self.count == self.index - 1
    }
}

impl FromStr for Shard {
    type Err = ShardError;

    /// `K/N` with 1 ≤ K ≤ N, e.g. `2/4`.
    fn from_str(s: &str) -> Result<Self, ShardError> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| ShardError::Form(s.to_string()))?;
        let i: usize = i.parse().map_err(|_| ShardError::Index(s.to_string()))?;
        let n: usize = n.parse().map_err(|_| ShardError::Count(s.to_string()))?;
        Shard::new(i, n).map_err(|_| ShardError::Range(s.to_string()))
    }
}

impl fmt::Display for Shard {
    /// `K/N`, as [`Shard::from_str`] reads it.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_what_it_displays() {
        let s: Shard = "2/4".parse().unwrap();
        assert_eq!((s.index(), s.count()), (2, 4));
        assert_eq!(s.to_string(), "2/4");
        assert_eq!(s, Shard::new(2, 4).unwrap());
    }

    #[test]
    fn errors_say_what_is_wrong() {
        let e = |s: &str| s.parse::<Shard>().unwrap_err().to_string();
        assert_eq!(e("2"), "shard \"2\" must be I/N");
        assert_eq!(e("x/2"), "bad shard index in \"x/2\"");
        assert_eq!(e("1/y"), "bad shard count in \"1/y\"");
        assert_eq!(e("3/2"), "shard \"3/2\" needs 1 ≤ I ≤ N");
        assert_eq!(e("0/2"), "shard \"0/2\" needs 1 ≤ I ≤ N");
        assert_eq!(e("0/0"), "shard \"0/0\" needs 1 ≤ I ≤ N");
        assert_eq!(
            Shard::new(3, 2).unwrap_err().to_string(),
            "shard \"3/2\" needs 1 ≤ I ≤ N"
        );
    }

    #[test]
    fn the_shards_of_one_count_split_the_samples() {
        for n in 1..6 {
            for pos in 0..40 {
                let owners: Vec<usize> = (1..=n)
                    .filter(|&k| Shard::new(k, n).unwrap().contains(pos))
                    .collect();
                // The rule the three copies it replaces wrote: `pos % n == k − 1`.
                assert_eq!(owners, vec![pos % n + 1], "position {pos} of {n} shards");
            }
        }
    }
}
