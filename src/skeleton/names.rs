//! What joint names say about body side and role, in every common convention.
//!
//! Side: `Left`/`Right` anywhere (`LeftUpLeg`, `HIP_LEFT`), a lone `L`/`R` token
//! (`L_Hand`, `Hand_L`, `hand.L`, `UpperArm-R`), a lower-case `l`/`r` before a
//! capital (`lThigh`, `rShldr`), an upper-case `L`/`R` before a capitalised word
//! (`LHipJoint`, `RThumb`), and the ASF style `l`/`r` before a known bone word
//! (`lfemur`, `rhumerus`). Roles: finger, face, twist/helper joints, which the
//! structural mapper ignores.

/// Body side told by a name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The body's left.
    Left,
    /// The body's right.
    Right,
}

/// The part of a name after the last `:` (`mixamorig:Hips` -> `Hips`).
fn tail(name: &str) -> &str {
    name.rsplit(':').next().unwrap_or(name)
}

/// Splits a name into words at separators, lower-to-upper case changes and
/// before the last capital of a capital run followed by lower case (`LHipJoint`
/// -> `L`, `Hip`, `Joint`).
fn tokens(name: &str) -> Vec<String> {
    let chars: Vec<char> = tail(name).chars().collect();
    let mut out = Vec::new();
    let mut cur = String::new();
    for (i, &c) in chars.iter().enumerate() {
        if !c.is_alphanumeric() {
            if !cur.is_empty() {
                out.push(std::mem::take(&mut cur));
            }
            continue;
        }
        let prev = if i > 0 { Some(chars[i - 1]) } else { None };
        let next = chars.get(i + 1).copied();
        let boundary = match prev {
            Some(p) if p.is_alphanumeric() => {
                (p.is_lowercase() && c.is_uppercase())
                    || (p.is_uppercase()
                        && c.is_uppercase()
                        && next.is_some_and(|n| n.is_lowercase()))
                    || (p.is_ascii_digit() != c.is_ascii_digit())
            }
            _ => false,
        };
        if boundary && !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
        cur.push(c);
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Bone words that ASF-style names put straight after `l`/`r` (`lfemur`).
const BONE_WORDS: [&str; 32] = [
    "femur", "tibia", "foot", "toes", "toe", "humerus", "radius", "wrist", "hand", "fingers",
    "thumb", "clavicle", "hipjoint", "shoulder", "elbow", "knee", "hip", "ankle", "collar",
    "shldr", "forearm", "thigh", "shin", "uparm", "lowarm", "upleg", "lowleg", "arm", "leg",
    "ball", "heel", "index",
];

/// The side a joint name states, if any.
pub fn side_of(name: &str) -> Option<Side> {
    let lower = tail(name).to_lowercase();
    if lower.contains("left") {
        return Some(Side::Left);
    }
    if lower.contains("right") {
        return Some(Side::Right);
    }
    let toks = tokens(name);
    for (i, t) in toks.iter().enumerate() {
        // `L5`, `T12`: vertebrae, not sides.
        if toks
            .get(i + 1)
            .is_some_and(|n| n.chars().all(|c| c.is_ascii_digit()))
        {
            continue;
        }
        match t.as_str() {
            "L" | "l" | "Lf" | "Lt" => return Some(Side::Left),
            "R" | "r" | "Rt" => return Some(Side::Right),
            _ => {}
        }
    }
    // `LHip` / `lThigh` split into "L"/"l" + word above; ASF `lfemur` stays whole.
    let folded: String = lower.chars().filter(|c| c.is_alphanumeric()).collect();
    for (prefix, side) in [('l', Side::Left), ('r', Side::Right)] {
        if let Some(rest) = folded.strip_prefix(prefix)
            && BONE_WORDS.iter().any(|w| rest.starts_with(w))
        {
            return Some(side);
        }
    }
    None
}

fn folded(name: &str) -> String {
    tail(name)
        .chars()
        .filter(|c| c.is_alphanumeric())
        .flat_map(|c| c.to_lowercase())
        .collect()
}

/// True for finger joints (`LeftHandIndex1`, `lThumb2`, `RightFingerBase`, `HandTipLeft`).
pub fn is_finger(name: &str) -> bool {
    let f = folded(name);
    [
        "thumb", "index", "middle", "ring", "pinky", "little", "finger", "carpal", "handtip",
        "mid1", "mid2", "mid3", "pinkie",
    ]
    .iter()
    .any(|w| f.contains(w))
}

/// True for face joints (eyes, jaw, lips, ...).
pub fn is_face(name: &str) -> bool {
    const WORDS: [&str; 12] = [
        "eye", "jaw", "lip", "brow", "tongue", "teeth", "cheek", "nose", "ear", "lid", "mouth",
        "chin",
    ];
    tokens(name).iter().any(|t| {
        let t = t.to_lowercase();
        WORDS.iter().any(|w| t.starts_with(w))
    })
}

/// True for twist, roll and helper joints, which sit along a bone.
pub fn is_helper(name: &str) -> bool {
    let f = folded(name);
    [
        "twist",
        "roll",
        "helper",
        "adjust",
        "share",
        "corrective",
        "dummy",
    ]
    .iter()
    .any(|w| f.contains(w))
}

/// True when a leaf's name says it marks a bone's tip (`Head_end`, `HeadTop_End`, `HeadNub`).
pub fn is_tip(name: &str) -> bool {
    let f = folded(name);
    ["end", "top", "nub", "tip", "site"]
        .iter()
        .any(|w| f.ends_with(w))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sides_in_every_convention() {
        let left = [
            "LeftUpLeg",
            "mixamorig:LeftHand",
            "HIP_LEFT",
            "L_Hand",
            "Hand_L",
            "hand.L",
            "UpperArm-L",
            "lThigh",
            "lShldr",
            "LHipJoint",
            "lfemur",
            "lhumerus",
            "KneeLeft",
            "l_knee",
        ];
        let right = [
            "RightToe",
            "R_Foot",
            "Foot_R",
            "rShin",
            "RHipJoint",
            "rtibia",
            "foot.r",
        ];
        for (names, side) in [(&left[..], Side::Left), (&right[..], Side::Right)] {
            for n in names {
                assert_eq!(side_of(n), Some(side), "{n}");
            }
        }
        for n in [
            "Hips",
            "LowerBack",
            "lowerneck",
            "Spine",
            "Head",
            "Chest",
            "L5",
            "Ab",
            "root",
            "hip",
            "abdomen",
            "lowerarm",
        ] {
            assert_eq!(side_of(n), None, "{n}");
        }
    }

    #[test]
    fn roles() {
        assert!(is_finger("LeftHandIndex1") && is_finger("lThumb2") && is_finger("HandTipLeft"));
        assert!(!is_finger("LeftHand"));
        assert!(is_face("LeftEye") && is_face("jaw") && !is_face("Head"));
        assert!(is_helper("LeftForeArmTwist") && is_helper("RightUpLegRoll"));
        assert!(is_tip("Head_end") && is_tip("HeadTop_End") && !is_tip("Head"));
    }
}
