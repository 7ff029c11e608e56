//! One part of a job split `M` ways, as `pnvs dataset --shard` and `pnvs synthesize --shard`
//! take it: shard `K/M` holds the items `i` (in the job's order) with `i mod M = K − 1`, so `M`
//! jobs of a batch scheduler cover every item once, with no overlap.

use std::fmt;
use std::str::FromStr;

/// Shard `K` of `M` (`1 ≤ K ≤ M`).
///
/// # Examples
/// ```
/// use pnvs_tools::shard::Shard;
/// let shard: Shard = "2/3".parse().unwrap();
/// assert_eq!((0..7).filter(|&i| shard.holds(i)).collect::<Vec<_>>(), [1, 4]);
/// assert!("0/3".parse::<Shard>().is_err());
/// assert!("4/3".parse::<Shard>().is_err());
/// assert!("2-3".parse::<Shard>().is_err());
/// assert_eq!(Shard::ALL.to_string(), "1/1");
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    k: usize,
    m: usize,
}

impl Shard {
    /// The whole job: `1/1`.
    pub const ALL: Self = Self { k: 1, m: 1 };

    /// Shard `k` of `m`.
    ///
    /// # Errors
    /// A message unless `1 ≤ k ≤ m`.
    pub fn new(k: usize, m: usize) -> Result<Self, String> {
        if m == 0 || k == 0 || k > m {
            return Err(format!("shard {k}/{m}: need 1 ≤ K ≤ M"));
        }
        Ok(Self { k, m })
    }

    /// Whether item `i` (0-based, in the job's order) belongs to this shard.
    #[must_use]
    pub const fn holds(self, i: usize) -> bool {
        i % self.m == self.k - 1
    }

    /// Whether this is the whole job.
    #[must_use]
    pub const fn is_all(self) -> bool {
        self.m == 1
    }

    /// `K`, 1-based.
    #[must_use]
    pub const fn index(self) -> usize {
        self.k
    }

    /// `M`.
    #[must_use]
    pub const fn count(self) -> usize {
        self.m
    }
}

impl FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let (k, m) = s
            .split_once('/')
            .ok_or_else(|| format!("expected K/M such as 2/4, got {s:?}"))?;
        let number = |x: &str| x.trim().parse::<usize>().map_err(|e| format!("{x:?}: {e}"));
        Self::new(number(k)?, number(m)?)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.k, self.m)
    }
}
