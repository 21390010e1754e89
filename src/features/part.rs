//! Body parts and the joint blocks whose channels form their features (Table 1).

use crate::skeleton::standard_body::Point;

/// How a block's frames are turned into the facing frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NormMode {
    /// Every frame by its own waist facing and position (head, arms, chest).
    PerFrame,
    /// Every frame by the first frame's (legs: travel and turning stay visible).
    FirstFrame,
}

/// One joint of a part, with its normalisation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Block {
    /// The joint.
    pub point: Point,
    /// Its normalisation.
    pub norm: NormMode,
}

/// A body part (the paper's five plus `whole`, our addition).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
pub enum Part {
    /// Head (skull base).
    #[serde(rename = "head")]
    Head,
    /// Right wrist, elbow, shoulder.
    #[serde(rename = "right-arm")]
    RightArm,
    /// Left wrist, elbow, shoulder.
    #[serde(rename = "left-arm")]
    LeftArm,
    /// Waist.
    #[serde(rename = "chest")]
    Chest,
    /// Both ankles, both knees, waist.
    #[serde(rename = "legs")]
    Legs,
    /// All five parts concatenated.
    #[serde(rename = "whole")]
    Whole,
}

const fn pf(point: Point) -> Block {
    Block {
        point,
        norm: NormMode::PerFrame,
    }
}
const fn ff(point: Point) -> Block {
    Block {
        point,
        norm: NormMode::FirstFrame,
    }
}

const HEAD: [Block; 1] = [pf(Point::Head)];
const RIGHT_ARM: [Block; 3] = [pf(Point::RWrist), pf(Point::RElbow), pf(Point::RShoulder)];
const LEFT_ARM: [Block; 3] = [pf(Point::LWrist), pf(Point::LElbow), pf(Point::LShoulder)];
const CHEST: [Block; 1] = [pf(Point::Waist)];
const LEGS: [Block; 5] = [
    ff(Point::LAnkle),
    ff(Point::RAnkle),
    ff(Point::LKnee),
    ff(Point::RKnee),
    ff(Point::Waist),
];
/// The five parts in order (the whole body's feature vector is their concatenation).
const PARTS: [&[Block]; 5] = [&HEAD, &RIGHT_ARM, &LEFT_ARM, &CHEST, &LEGS];
const WHOLE: [Block; 13] = concatenated();

/// [`PARTS`] one after the other (a const fn: the table is built at compile
/// time, and a part's change shows in the whole body's at once).
const fn concatenated() -> [Block; 13] {
    let mut out = [pf(Point::Head); 13];
    let (mut k, mut p) = (0, 0);
    while p < PARTS.len() {
        let mut i = 0;
        while i < PARTS[p].len() {
            out[k] = PARTS[p][i];
            k += 1;
            i += 1;
        }
        p += 1;
    }
    out
}

impl Part {
    /// Every part, `whole` last.
    pub const ALL: [Part; 6] = [
        Part::Head,
        Part::RightArm,
        Part::LeftArm,
        Part::Chest,
        Part::Legs,
        Part::Whole,
    ];

    /// The CLI/JSON name: `head`, `right-arm`, `left-arm`, `chest`, `legs`, `whole`.
    pub fn name(self) -> &'static str {
        match self {
            Part::Head => "head",
            Part::RightArm => "right-arm",
            Part::LeftArm => "left-arm",
            Part::Chest => "chest",
            Part::Legs => "legs",
            Part::Whole => "whole",
        }
    }

    /// Parses a part name (also accepts `right_arm`, `rarm`, `larm`, `body`).
    pub fn from_name(s: &str) -> Option<Part> {
        // The stored spelling first, without allocating (a catalogue parses
        // one per motion).
        if let Some(p) = Part::ALL.iter().copied().find(|p| p.name() == s) {
            return Some(p);
        }
        Some(match s.to_ascii_lowercase().replace('_', "-").as_str() {
            "head" => Part::Head,
            "right-arm" | "rarm" | "r-arm" => Part::RightArm,
            "left-arm" | "larm" | "l-arm" => Part::LeftArm,
            "chest" | "waist" => Part::Chest,
            "legs" | "leg" => Part::Legs,
            "whole" | "body" | "all" => Part::Whole,
            _ => return None,
        })
    }

    /// The joint blocks of the part, in vector order.
    pub fn blocks(self) -> &'static [Block] {
        match self {
            Part::Head => &HEAD,
            Part::RightArm => &RIGHT_ARM,
            Part::LeftArm => &LEFT_ARM,
            Part::Chest => &CHEST,
            Part::Legs => &LEGS,
            Part::Whole => &WHOLE,
        }
    }

    /// The joint whose rotation the segmenter follows (method.md section 8): the
    /// wrist for an arm, the head for the head, the waist otherwise.
    pub fn focus_point(self) -> Point {
        match self {
            Part::Head => Point::Head,
            Part::RightArm => Point::RWrist,
            Part::LeftArm => Point::LWrist,
            Part::Chest | Part::Legs | Part::Whole => Point::Waist,
        }
    }
}

impl std::fmt::Display for Part {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Part {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Part::from_name(s).ok_or_else(|| {
            format!("unknown part `{s}`; expected head, right-arm, left-arm, chest, legs or whole")
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The whole body's blocks are the five parts' blocks in order, every
    /// one of them (none left at the fill value).
    #[test]
    fn whole_is_the_parts_concatenated() {
        assert_eq!(WHOLE.to_vec(), PARTS.concat());
        assert_eq!(PARTS.iter().map(|p| p.len()).sum::<usize>(), WHOLE.len());
    }
}
