//! The PNVS dataset's own files, as the dataset and `pnvs dataset` write them.
//!
//! A set folder holds `train.txt` / `val.txt` (split files: one `scene room index` line per
//! source-target pair), `{source,target}_image/`, `source_depth/` (16-bit PNG, [`crate::depth`]),
//! `{source,target}_camera/*.txt` (camera files), `{source,target}_layout/*.txt` (`layout.txt`,
//! [`crate::layout`]) and, in our sets, `*_visibility/*.txt` (corner visibility files).
//!
//! Camera files: the camera position `x y z` in millimetres, whitespace-separated, in the
//! dataset's world frame; `z` is the height above the floor. Exactly three numbers: the one rule
//! every reader in the project follows.

use pnvs_core::{DVec3, Limits};

use crate::{FileKind, FormatError, LineFault, line_error, number, text};

/// One line of a split file: a source view and one of its targets.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SplitEntry {
    /// Scene name.
    pub scene: String,
    /// Room name within the scene.
    pub room: String,
    /// Target index: the target's file stem is `{scene}_{room}_{index}`.
    pub index: usize,
}

impl SplitEntry {
    /// The source view's file stem, `{scene}_{room}`.
    ///
    /// # Examples
    /// ```
    /// let e = pnvs_formats::dataset::SplitEntry { scene: "3".into(), room: "0".into(), index: 2 };
    /// assert_eq!(e.source(), "3_0");
    /// ```
    #[must_use]
    pub fn source(&self) -> String {
        format!("{}_{}", self.scene, self.room)
    }

    /// The target view's file stem, `{scene}_{room}_{index}`.
    ///
    /// # Examples
    /// ```
    /// let e = pnvs_formats::dataset::SplitEntry { scene: "3".into(), room: "0".into(), index: 2 };
    /// assert_eq!(e.target(), "3_0_2");
    /// ```
    #[must_use]
    pub fn target(&self) -> String {
        format!("{}_{}", self.source(), self.index)
    }
}

/// Parses a split file: blank lines are ignored, every other line is `scene room index`.
///
/// # Errors
/// [`FormatError::Line`] naming the line, [`FormatError::Limit`] / [`FormatError::NotText`] for
/// the bytes.
///
/// # Examples
/// ```
/// use pnvs_formats::dataset::parse_split;
/// let entries = parse_split(b"12 0 1\n\n12 0 2\n", &pnvs_core::Limits::DEFAULT).unwrap();
/// assert_eq!(entries.len(), 2);
/// assert_eq!(entries[1].target(), "12_0_2");
/// assert!(parse_split(b"12 0 x\n", &pnvs_core::Limits::DEFAULT).is_err());
/// ```
pub fn parse_split(bytes: &[u8], limits: &Limits) -> Result<Vec<SplitEntry>, FormatError> {
    let text = text(bytes, FileKind::Split, limits)?;
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let bad = line_error(FileKind::Split, n + 1);
        let fields: Vec<&str> = line.split_whitespace().collect();
        if fields.is_empty() {
            continue;
        }
        let [scene, room, index] = fields.as_slice() else {
            return Err(bad(LineFault::FieldCount {
                expected: 3,
                found: fields.len(),
            }));
        };
        let index = index.parse().map_err(|_| bad(LineFault::NotAnInteger))?;
        out.push(SplitEntry {
            scene: (*scene).to_owned(),
            room: (*room).to_owned(),
            index,
        });
    }
    Ok(out)
}

/// Formats split entries, one `scene room index` line each.
///
/// # Examples
/// ```
/// use pnvs_formats::dataset::{SplitEntry, format_split, parse_split};
/// let entries = vec![SplitEntry { scene: "7".into(), room: "0".into(), index: 1 }];
/// let text = format_split(&entries);
/// assert_eq!(text, "7 0 1\n");
/// assert_eq!(parse_split(text.as_bytes(), &pnvs_core::Limits::DEFAULT).unwrap(), entries);
/// ```
#[must_use]
pub fn format_split(entries: &[SplitEntry]) -> String {
    entries
        .iter()
        .map(|e| format!("{} {} {}\n", e.scene, e.room, e.index))
        .collect()
}

/// Parses a camera file: `x y z` in millimetres (module docs), returned in metres.
///
/// # Errors
/// [`FormatError::Line`] unless the file is exactly three finite numbers.
///
/// # Examples
/// ```
/// use pnvs_formats::dataset::parse_camera;
/// assert_eq!(parse_camera("1000 -500 1600\n").unwrap(), pnvs_core::DVec3::new(1.0, -0.5, 1.6));
/// assert!(parse_camera("1000 -500").is_err());
/// assert!(parse_camera("1000 -500 1600 7").is_err());
/// assert!(parse_camera("1000 nan 1600").is_err());
/// ```
pub fn parse_camera(text: &str) -> Result<DVec3, FormatError> {
    let bad = line_error(FileKind::Camera, 1);
    let fields: Vec<&str> = text.split_whitespace().take(4).collect();
    let [x, y, z] = fields.as_slice() else {
        return Err(bad(LineFault::FieldCount {
            expected: 3,
            found: text.split_whitespace().count(),
        }));
    };
    let v = |s: &str| number(s).map_err(bad);
    Ok(DVec3::new(v(x)?, v(y)?, v(z)?) / 1000.0)
}

/// Parses a camera file's bytes with the text limits ([`parse_camera`]).
///
/// # Errors
/// As [`parse_camera`], and [`FormatError::Limit`] / [`FormatError::NotText`].
///
/// # Examples
/// ```
/// let p = pnvs_formats::dataset::read_camera(b"0 0 1500", &pnvs_core::Limits::DEFAULT).unwrap();
/// assert_eq!(p.z, 1.5);
/// ```
pub fn read_camera(bytes: &[u8], limits: &Limits) -> Result<DVec3, FormatError> {
    parse_camera(text(bytes, FileKind::Camera, limits)?)
}

/// Formats a camera position (metres) as a camera file, to 0.1 mm.
///
/// # Examples
/// ```
/// let text = pnvs_formats::dataset::format_camera(pnvs_core::DVec3::new(1.0, -0.5, 1.6));
/// assert_eq!(text, "1000.0 -500.0 1600.0\n");
/// ```
#[must_use]
pub fn format_camera(p: DVec3) -> String {
    format!(
        "{:.1} {:.1} {:.1}\n",
        p.x * 1000.0,
        p.y * 1000.0,
        p.z * 1000.0
    )
}

/// Parses a visibility file: one `0` or `1` per line, per wall corner in polygon order.
///
/// # Errors
/// [`FormatError::Line`] for another value, [`FormatError::Limit`] / [`FormatError::NotText`].
///
/// # Examples
/// ```
/// use pnvs_formats::dataset::parse_visibility;
/// assert_eq!(parse_visibility(b"1\n0\n1\n", &pnvs_core::Limits::DEFAULT).unwrap(), [true, false, true]);
/// assert!(parse_visibility(b"1\n2\n", &pnvs_core::Limits::DEFAULT).is_err());
/// ```
pub fn parse_visibility(bytes: &[u8], limits: &Limits) -> Result<Vec<bool>, FormatError> {
    let text = text(bytes, FileKind::Visibility, limits)?;
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let value = match line.trim() {
            "" => continue,
            "0" => false,
            "1" => true,
            _ => {
                return Err(line_error(FileKind::Visibility, n + 1)(
                    LineFault::NotAnInteger,
                ));
            }
        };
        limits.check_corners(out.len() + 1)?;
        out.push(value);
    }
    Ok(out)
}

/// Formats corner visibility, one `0`/`1` per line.
///
/// # Examples
/// ```
/// assert_eq!(pnvs_formats::dataset::format_visibility(&[true, false]), "1\n0\n");
/// ```
#[must_use]
pub fn format_visibility(visible: &[bool]) -> String {
    visible
        .iter()
        .map(|&v| if v { "1\n" } else { "0\n" })
        .collect()
}

/// How dataset world axes map to camera axes: each camera axis is a signed world axis.
///
/// Our synthetic data has world axes equal to camera axes ([`Axes::IDENTITY`]); for the real
/// PNVS dataset the mapping is not documented, so readers take it as an option (`--axes`).
///
/// # Examples
/// ```
/// use pnvs_formats::dataset::Axes;
/// let a: Axes = "-y, x, z".parse().unwrap();
/// assert_eq!(a.apply(pnvs_core::DVec3::new(1.0, 2.0, 3.0)), pnvs_core::DVec3::new(-2.0, 1.0, 3.0));
/// assert_eq!(a.to_string(), "-y,x,z");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axes([(usize, f64); 3]);

impl Axes {
    /// World axes equal to camera axes.
    pub const IDENTITY: Self = Self([(0, 1.0), (1, 1.0), (2, 1.0)]);

    /// Maps a world-frame vector to the camera frame.
    ///
    /// # Examples
    /// ```
    /// let v = pnvs_core::DVec3::new(1.0, 2.0, 3.0);
    /// assert_eq!(pnvs_formats::dataset::Axes::IDENTITY.apply(v), v);
    /// ```
    #[must_use]
    pub fn apply(&self, v: DVec3) -> DVec3 {
        let pick = |(axis, sign): (usize, f64)| v[axis] * sign;
        DVec3::new(pick(self.0[0]), pick(self.0[1]), pick(self.0[2]))
    }
}

impl core::str::FromStr for Axes {
    type Err = FormatError;

    /// Parses `"x,y,z"`-style mappings such as `"-y,x,z"` (camera X = −world y, …).
    fn from_str(text: &str) -> Result<Self, FormatError> {
        let bad = line_error(FileKind::Axes, 1);
        let parts: Vec<&str> = text.split(',').map(str::trim).collect();
        if parts.len() != 3 {
            return Err(bad(LineFault::FieldCount {
                expected: 3,
                found: parts.len(),
            }));
        }
        let mut out = [(0, 1.0); 3];
        let mut seen = [false; 3];
        for (slot, part) in out.iter_mut().zip(&parts) {
            let (sign, name) = match part.strip_prefix('-') {
                Some(rest) => (-1.0, rest),
                None => (1.0, part.strip_prefix('+').unwrap_or(part)),
            };
            let axis = match name {
                "x" => 0,
                "y" => 1,
                "z" => 2,
                _ => return Err(bad(LineFault::BadAxis)),
            };
            if seen[axis] {
                return Err(bad(LineFault::BadAxis));
            }
            seen[axis] = true;
            *slot = (axis, sign);
        }
        Ok(Self(out))
    }
}

impl core::fmt::Display for Axes {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        for (k, (axis, sign)) in self.0.iter().enumerate() {
            let sep = if k > 0 { "," } else { "" };
            let sign = if *sign < 0.0 { "-" } else { "" };
            write!(f, "{sep}{sign}{}", ["x", "y", "z"][*axis])?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_parse_and_refuse() {
        assert_eq!("x,y,z".parse::<Axes>().unwrap(), Axes::IDENTITY);
        for bad in ["x,y", "x,x,z", "x,y,w", ""] {
            assert!(
                matches!(
                    bad.parse::<Axes>(),
                    Err(FormatError::Line {
                        file: FileKind::Axes,
                        ..
                    })
                ),
                "{bad}"
            );
        }
    }

    #[test]
    fn camera_lines_follow_one_rule() {
        let count = |found| LineFault::FieldCount { expected: 3, found };
        for (text, fault) in [
            ("1 2", count(2)),
            ("1 2 3 4", count(4)),
            ("", count(0)),
            ("1 x 3", LineFault::NotFinite),
        ] {
            assert!(
                matches!(parse_camera(text), Err(FormatError::Line { fault: f, .. }) if f == fault),
                "{text:?}"
            );
        }
        let p = DVec3::new(1.25, -3.5, 1.6);
        assert!((parse_camera(&format_camera(p)).unwrap() - p).length() < 1e-4);
    }

    #[test]
    fn split_lines_name_the_line() {
        assert!(matches!(
            parse_split(b"1 0 0\n1 0\n", &Limits::DEFAULT),
            Err(FormatError::Line {
                file: FileKind::Split,
                line: 2,
                fault: LineFault::FieldCount {
                    expected: 3,
                    found: 2
                }
            })
        ));
    }
}
