//! Named postures and the transitions between them (the synthetic vocabulary).
//!
//! A posture is a set of joint angles in degrees, turned into LOCAL rotations
//! relative to the arms-down reference skeleton ([`Posture::local_rotations`]);
//! `skeleton::to_rest` converts them for a T-pose skeleton. Axes of the
//! reference (at rest every joint frame is aligned with the body): x = left,
//! y = up, z = forward.
//!
//! A basic motion is a transition "start posture -> end posture", named
//! `"<start> -> <end>"`, e.g. `hikite -> chudan tsuki`. Words are shared across
//! names so that word pairs disambiguate (`chudan` with `tsuki` and with `uke`).

use glam::DQuat;

use super::skeleton::{N_JOINTS, j};

/// Trunk-like joint angles (Hips, Spine, Chest, Neck, Head), degrees.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Trunk {
    /// Forward flexion (bend forward), about +x.
    pub flex: f64,
    /// Turn to the body's left, about +y.
    pub yaw: f64,
    /// Lateral bend to the body's left.
    pub bend: f64,
}

/// Arm angles, degrees; anatomical signs (same meaning on both sides).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Arm {
    /// Clavicle elevation (Shoulder joint).
    pub clavicle: f64,
    /// Shoulder flexion: raise the arm forward (negative: backward).
    pub flex: f64,
    /// Shoulder abduction: raise the arm sideways, away from the body.
    pub abd: f64,
    /// Internal rotation of the upper arm about its own axis.
    pub twist: f64,
    /// Elbow flexion.
    pub elbow: f64,
    /// Wrist flexion.
    pub wrist: f64,
}

/// Leg angles, degrees; anatomical signs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Leg {
    /// Hip flexion: thigh forward/up (negative: backward).
    pub flex: f64,
    /// Hip abduction: thigh sideways, away from the body.
    pub abd: f64,
    /// Internal rotation of the thigh (toes inward).
    pub twist: f64,
    /// Knee flexion.
    pub knee: f64,
    /// Ankle dorsiflexion (toes up; negative: pointed).
    pub ankle: f64,
}

/// A full-body posture (degrees), relative to the arms-down reference.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Posture {
    /// Pelvis orientation relative to the take's facing.
    pub hips: Trunk,
    /// Lower back.
    pub spine: Trunk,
    /// Upper back.
    pub chest: Trunk,
    /// Neck.
    pub neck: Trunk,
    /// Head.
    pub head: Trunk,
    /// Left arm (+x side).
    pub arm_l: Arm,
    /// Right arm.
    pub arm_r: Arm,
    /// Left leg.
    pub leg_l: Leg,
    /// Right leg.
    pub leg_r: Leg,
}

impl Trunk {
    fn map(self, f: &mut impl FnMut(f64) -> f64) -> Self {
        Trunk {
            flex: f(self.flex),
            yaw: f(self.yaw),
            bend: f(self.bend),
        }
    }
    fn mirrored(self) -> Self {
        Trunk {
            flex: self.flex,
            yaw: -self.yaw,
            bend: -self.bend,
        }
    }
    fn rotation(self) -> DQuat {
        DQuat::from_rotation_y(self.yaw.to_radians())
            * DQuat::from_rotation_x(self.flex.to_radians())
            * DQuat::from_rotation_z(-self.bend.to_radians())
    }
}

impl Arm {
    fn map(self, f: &mut impl FnMut(f64) -> f64) -> Self {
        Arm {
            clavicle: f(self.clavicle),
            flex: f(self.flex),
            abd: f(self.abd),
            twist: f(self.twist),
            elbow: f(self.elbow),
            wrist: f(self.wrist),
        }
    }
}

impl Leg {
    fn map(self, f: &mut impl FnMut(f64) -> f64) -> Self {
        Leg {
            flex: f(self.flex),
            abd: f(self.abd),
            twist: f(self.twist),
            knee: f(self.knee),
            ankle: f(self.ankle),
        }
    }
}

/// Side sign: +1 for the left (+x) side, -1 for the right.
fn limb_root(flex: f64, abd: f64, twist: f64, side: f64) -> DQuat {
    DQuat::from_rotation_x(-flex.to_radians())
        * DQuat::from_rotation_z((side * abd).to_radians())
        * DQuat::from_rotation_y((-side * twist).to_radians())
}

impl Posture {
    /// Applies `f` to every angle (e.g. amplitude scaling, jitter).
    pub fn map(self, mut f: impl FnMut(f64) -> f64) -> Self {
        Posture {
            hips: self.hips.map(&mut f),
            spine: self.spine.map(&mut f),
            chest: self.chest.map(&mut f),
            neck: self.neck.map(&mut f),
            head: self.head.map(&mut f),
            arm_l: self.arm_l.map(&mut f),
            arm_r: self.arm_r.map(&mut f),
            leg_l: self.leg_l.map(&mut f),
            leg_r: self.leg_r.map(&mut f),
        }
    }

    /// The left/right mirror image (x -> -x).
    pub fn mirrored(self) -> Self {
        Posture {
            hips: self.hips.mirrored(),
            spine: self.spine.mirrored(),
            chest: self.chest.mirrored(),
            neck: self.neck.mirrored(),
            head: self.head.mirrored(),
            arm_l: self.arm_r,
            arm_r: self.arm_l,
            leg_l: self.leg_r,
            leg_r: self.leg_l,
        }
    }

    /// Local rotations (parent frame <- joint frame) of every joint relative to
    /// the arms-down reference skeleton; End Sites get the identity.
    pub fn local_rotations(&self) -> [DQuat; N_JOINTS] {
        let mut r = [DQuat::IDENTITY; N_JOINTS];
        r[j::HIPS] = self.hips.rotation();
        r[j::SPINE] = self.spine.rotation();
        r[j::CHEST] = self.chest.rotation();
        r[j::NECK] = self.neck.rotation();
        r[j::HEAD] = self.head.rotation();
        for (arm, side, sh, ua, la, ha) in [
            (
                &self.arm_l,
                1.0,
                j::SHOULDER_L,
                j::UPPER_ARM_L,
                j::LOWER_ARM_L,
                j::HAND_L,
            ),
            (
                &self.arm_r,
                -1.0,
                j::SHOULDER_R,
                j::UPPER_ARM_R,
                j::LOWER_ARM_R,
                j::HAND_R,
            ),
        ] {
            r[sh] = DQuat::from_rotation_z((side * arm.clavicle).to_radians());
            r[ua] = limb_root(arm.flex, arm.abd, arm.twist, side);
            r[la] = DQuat::from_rotation_x(-arm.elbow.to_radians());
            r[ha] = DQuat::from_rotation_x(-arm.wrist.to_radians());
        }
        for (leg, side, ul, ll, ft) in [
            (&self.leg_l, 1.0, j::UPPER_LEG_L, j::LOWER_LEG_L, j::FOOT_L),
            (&self.leg_r, -1.0, j::UPPER_LEG_R, j::LOWER_LEG_R, j::FOOT_R),
        ] {
            r[ul] = limb_root(leg.flex, leg.abd, leg.twist, side);
            r[ll] = DQuat::from_rotation_x(leg.knee.to_radians());
            r[ft] = DQuat::from_rotation_x(-leg.ankle.to_radians());
        }
        r
    }
}

const fn arm(clavicle: f64, flex: f64, abd: f64, twist: f64, elbow: f64, wrist: f64) -> Arm {
    Arm {
        clavicle,
        flex,
        abd,
        twist,
        elbow,
        wrist,
    }
}
const fn leg(flex: f64, abd: f64, twist: f64, knee: f64, ankle: f64) -> Leg {
    Leg {
        flex,
        abd,
        twist,
        knee,
        ankle,
    }
}
const fn trunk(flex: f64, yaw: f64, bend: f64) -> Trunk {
    Trunk { flex, yaw, bend }
}

/// Fist pulled back to the hip (the non-striking arm of most techniques).
const HIKITE_ARM: Arm = arm(0.0, -35.0, 12.0, 10.0, 120.0, 0.0);
/// Guard: fist forward at chest height.
const GUARD_FRONT: Arm = arm(3.0, 50.0, 15.0, 15.0, 85.0, 0.0);
/// Guard: rear fist near the chin.
const GUARD_REAR: Arm = arm(3.0, 35.0, 20.0, 15.0, 125.0, 0.0);
/// Front stance, left foot forward.
const FRONT_STANCE_L: (Leg, Leg) = (
    leg(30.0, 6.0, 0.0, 40.0, 5.0),
    leg(-20.0, 6.0, -10.0, 5.0, 0.0),
);
/// Fighting stance, left foot forward, both knees soft.
const FIGHT_STANCE_L: (Leg, Leg) = (
    leg(20.0, 5.0, 0.0, 25.0, 5.0),
    leg(-15.0, 5.0, -15.0, 20.0, 0.0),
);

/// Right-sided "middle block" (mirror gives the left one).
fn chudan_uke_r() -> Posture {
    let (l, r) = FIGHT_STANCE_L;
    Posture {
        chest: trunk(0.0, 20.0, 0.0),
        neck: trunk(0.0, -10.0, 0.0),
        arm_r: arm(5.0, 45.0, 35.0, -30.0, 95.0, 0.0),
        arm_l: HIKITE_ARM,
        leg_l: l,
        leg_r: r,
        ..Default::default()
    }
}

/// Right-sided "upper punch".
fn jodan_tsuki_r() -> Posture {
    let (l, r) = FIGHT_STANCE_L;
    Posture {
        hips: trunk(0.0, 10.0, 0.0),
        chest: trunk(0.0, 15.0, 0.0),
        neck: trunk(0.0, -15.0, 0.0),
        arm_r: arm(8.0, 110.0, -5.0, 0.0, 5.0, 0.0),
        arm_l: HIKITE_ARM,
        leg_l: l,
        leg_r: r,
        ..Default::default()
    }
}

fn kamae() -> Posture {
    let (l, r) = FIGHT_STANCE_L;
    Posture {
        hips: trunk(0.0, -20.0, 0.0),
        chest: trunk(5.0, -10.0, 0.0),
        neck: trunk(0.0, 15.0, 0.0),
        head: trunk(-5.0, 10.0, 0.0),
        arm_l: GUARD_FRONT,
        arm_r: GUARD_REAR,
        leg_l: l,
        leg_r: r,
        ..Default::default()
    }
}

/// The named postures, in a fixed order.
pub const POSTURE_NAMES: [&str; 13] = [
    "yoi",
    "kamae",
    "hikite",
    "chudan tsuki",
    "jodan uke",
    "gedan barai",
    "gedan tsuki",
    "mae geri",
    "yoko geri",
    "left chudan uke",
    "right chudan uke",
    "left jodan tsuki",
    "right jodan tsuki",
];

/// A posture by name: one of [`POSTURE_NAMES`] or an internal via-posture
/// (`"mae geri chamber"`, `"yoko geri chamber"`) used inside kicks.
pub fn posture(name: &str) -> Option<Posture> {
    let (fl, fr) = FRONT_STANCE_L;
    Some(match name {
        // Ready: feet apart, fists in front of the belt.
        "yoi" => {
            let a = arm(0.0, 15.0, 15.0, 25.0, 35.0, 0.0);
            let l = leg(0.0, 8.0, 0.0, 5.0, 0.0);
            Posture {
                arm_l: a,
                arm_r: a,
                leg_l: l,
                leg_r: l,
                ..Default::default()
            }
        }
        // Fighting guard, left side forward.
        "kamae" => kamae(),
        // Both fists chambered at the hips, front stance.
        "hikite" => Posture {
            spine: trunk(3.0, 0.0, 0.0),
            arm_l: HIKITE_ARM,
            arm_r: HIKITE_ARM,
            leg_l: fl,
            leg_r: fr,
            ..Default::default()
        },
        // Right straight punch to the solar plexus, left fist at the hip.
        "chudan tsuki" => Posture {
            hips: trunk(0.0, 10.0, 0.0),
            chest: trunk(0.0, 15.0, 0.0),
            neck: trunk(0.0, -20.0, 0.0),
            arm_r: arm(5.0, 85.0, -10.0, 0.0, 5.0, 0.0),
            arm_l: HIKITE_ARM,
            leg_l: fl,
            leg_r: fr,
            ..Default::default()
        },
        // Right rising block: forearm across above the forehead.
        "jodan uke" => Posture {
            chest: trunk(-5.0, 10.0, 0.0),
            head: trunk(-5.0, -10.0, 0.0),
            arm_r: arm(15.0, 125.0, 20.0, 70.0, 95.0, 10.0),
            arm_l: HIKITE_ARM,
            leg_l: fl,
            leg_r: fr,
            ..Default::default()
        },
        // Left downward sweep: arm extended down-forward-out, deep front stance.
        "gedan barai" => Posture {
            hips: trunk(0.0, -15.0, 0.0),
            chest: trunk(5.0, -20.0, 0.0),
            neck: trunk(0.0, 20.0, 0.0),
            head: trunk(10.0, 10.0, 0.0),
            arm_l: arm(0.0, 22.0, 30.0, 0.0, 5.0, 0.0),
            arm_r: HIKITE_ARM,
            leg_l: leg(38.0, 6.0, 0.0, 50.0, 10.0),
            leg_r: leg(-25.0, 6.0, -10.0, 3.0, 0.0),
            ..Default::default()
        },
        // Right punch to the lower level.
        "gedan tsuki" => Posture {
            spine: trunk(10.0, 0.0, 0.0),
            chest: trunk(5.0, 15.0, 0.0),
            head: trunk(10.0, -10.0, 0.0),
            arm_r: arm(0.0, 45.0, -5.0, 0.0, 5.0, 0.0),
            arm_l: HIKITE_ARM,
            leg_l: fl,
            leg_r: fr,
            ..Default::default()
        },
        // Right front kick, extended, guard kept.
        "mae geri" => Posture {
            spine: trunk(-10.0, 0.0, 0.0),
            head: trunk(10.0, 0.0, 0.0),
            arm_l: GUARD_FRONT,
            arm_r: GUARD_REAR,
            leg_l: leg(0.0, 5.0, 0.0, 15.0, 5.0),
            leg_r: leg(85.0, 0.0, 0.0, 10.0, -35.0),
            ..Default::default()
        },
        "mae geri chamber" => Posture {
            spine: trunk(-5.0, 0.0, 0.0),
            arm_l: GUARD_FRONT,
            arm_r: GUARD_REAR,
            leg_l: leg(0.0, 5.0, 0.0, 15.0, 5.0),
            leg_r: leg(100.0, 0.0, 0.0, 115.0, -30.0),
            ..Default::default()
        },
        // Right side kick: leg out to the right, trunk leaning left, eyes right.
        "yoko geri" => Posture {
            hips: trunk(0.0, 0.0, 20.0),
            spine: trunk(0.0, 0.0, 10.0),
            neck: trunk(0.0, -40.0, -10.0),
            head: trunk(0.0, -30.0, -10.0),
            arm_l: GUARD_REAR,
            arm_r: arm(5.0, 40.0, 60.0, 20.0, 60.0, 0.0),
            leg_l: leg(0.0, 5.0, 10.0, 15.0, 5.0),
            leg_r: leg(5.0, 60.0, 35.0, 8.0, 0.0),
            ..Default::default()
        },
        "yoko geri chamber" => Posture {
            hips: trunk(0.0, 15.0, 10.0),
            spine: trunk(0.0, 0.0, 5.0),
            neck: trunk(0.0, -40.0, -5.0),
            head: trunk(0.0, -30.0, -5.0),
            arm_l: GUARD_REAR,
            arm_r: GUARD_FRONT,
            leg_l: leg(0.0, 5.0, 10.0, 18.0, 5.0),
            leg_r: leg(80.0, 30.0, 30.0, 120.0, 0.0),
            ..Default::default()
        },
        "right chudan uke" => chudan_uke_r(),
        "left chudan uke" => chudan_uke_r().mirrored(),
        "right jodan tsuki" => jodan_tsuki_r(),
        "left jodan tsuki" => jodan_tsuki_r().mirrored(),
        _ => return None,
    })
}

/// A basic motion: a transition between two named postures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    /// Start posture (one of [`POSTURE_NAMES`]).
    pub from: &'static str,
    /// End posture.
    pub to: &'static str,
    /// Typical duration before performer tempo and jitter, seconds.
    pub base_duration_s: f64,
    /// Optional internal control posture the path bends towards (kick chamber).
    pub via: Option<&'static str>,
}

impl Transition {
    /// The label, `"<from> -> <to>"`.
    pub fn name(&self) -> String {
        format!("{} -> {}", self.from, self.to)
    }
}

const fn tr(from: &'static str, to: &'static str, base_duration_s: f64) -> Transition {
    Transition {
        from,
        to,
        base_duration_s,
        via: None,
    }
}
const fn tv(
    from: &'static str,
    to: &'static str,
    base_duration_s: f64,
    via: &'static str,
) -> Transition {
    Transition {
        from,
        to,
        base_duration_s,
        via: Some(via),
    }
}

/// The transition graph (every posture has at least one way out; every posture
/// but `yoi` is reachable from every other).
pub const TRANSITIONS: [Transition; 21] = [
    tr("yoi", "kamae", 1.1),
    tr("yoi", "gedan barai", 1.0),
    tr("yoi", "hikite", 0.9),
    tr("kamae", "left chudan uke", 0.8),
    tr("kamae", "right chudan uke", 0.8),
    tr("kamae", "right jodan tsuki", 0.7),
    tv("kamae", "yoko geri", 1.3, "yoko geri chamber"),
    tr("kamae", "hikite", 0.9),
    tr("hikite", "chudan tsuki", 0.7),
    tv("hikite", "mae geri", 1.1, "mae geri chamber"),
    tr("hikite", "gedan tsuki", 0.7),
    tr("gedan tsuki", "gedan barai", 0.8),
    tr("chudan tsuki", "jodan uke", 0.8),
    tr("jodan uke", "kamae", 1.0),
    tr("gedan barai", "chudan tsuki", 0.8),
    tr("left chudan uke", "right jodan tsuki", 0.7),
    tr("right chudan uke", "left jodan tsuki", 0.7),
    tr("left jodan tsuki", "kamae", 0.9),
    tr("right jodan tsuki", "kamae", 0.9),
    tv("mae geri", "kamae", 1.1, "mae geri chamber"),
    tv("yoko geri", "kamae", 1.3, "yoko geri chamber"),
];

/// Every word used in posture names, sorted, deduplicated.
pub fn vocabulary() -> Vec<&'static str> {
    let mut w: Vec<&'static str> = POSTURE_NAMES.iter().flat_map(|n| n.split(' ')).collect();
    w.sort_unstable();
    w.dedup();
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::skeleton::{RestPose, build_skeleton, global_positions};
    use glam::DVec3;

    fn hand_and_foot(p: &Posture) -> (DVec3, DVec3, DVec3, DVec3) {
        let s = build_skeleton(1.7, &[1.0; N_JOINTS], RestPose::ArmsDown);
        let rot = p.local_rotations();
        let tr: Vec<DVec3> = s.joints.iter().map(|j| j.offset).collect();
        let g = global_positions(&s, &rot, &tr);
        (g[j::HAND_L], g[j::HAND_R], g[j::TOES_L], g[j::TOES_R])
    }

    #[test]
    fn every_name_resolves_and_graph_is_closed() {
        for n in POSTURE_NAMES {
            assert!(posture(n).is_some(), "{n}");
            assert!(
                TRANSITIONS.iter().any(|t| t.from == n),
                "{n} has no way out"
            );
        }
        for t in TRANSITIONS {
            assert!(POSTURE_NAMES.contains(&t.from) && POSTURE_NAMES.contains(&t.to));
            if let Some(v) = t.via {
                assert!(posture(v).is_some());
            }
            assert!((0.6..=2.0).contains(&t.base_duration_s));
        }
        let names: Vec<String> = TRANSITIONS.iter().map(|t| t.name()).collect();
        let mut d = names.clone();
        d.sort();
        d.dedup();
        assert_eq!(d.len(), names.len());
        // Everything but yoi reachable from kamae.
        let mut seen = vec!["kamae"];
        let mut i = 0;
        while i < seen.len() {
            let from = seen[i];
            for t in TRANSITIONS.iter().filter(|t| t.from == from) {
                if !seen.contains(&t.to) {
                    seen.push(t.to);
                }
            }
            i += 1;
        }
        assert_eq!(seen.len(), POSTURE_NAMES.len() - 1);
    }

    #[test]
    fn postures_look_plausible() {
        // Hips at the origin; y up, z forward, x left.
        let (_, hr, _, _) = hand_and_foot(&posture("chudan tsuki").unwrap());
        assert!(
            hr.z > 45.0 && hr.y > 20.0,
            "right punch reaches forward {hr}"
        );
        let (_, hr, _, _) = hand_and_foot(&posture("right jodan tsuki").unwrap());
        let (hl, _, _, _) = hand_and_foot(&posture("left jodan tsuki").unwrap());
        assert!(hr.y > 60.0 && hl.y > 60.0, "{hr} {hl}");
        assert!((hl.x + hr.x).abs() < 1e-9);
        let (_, hr, _, _) = hand_and_foot(&posture("jodan uke").unwrap());
        assert!(hr.y > 65.0, "upper block above the head level {hr}");
        let (hl, _, _, _) = hand_and_foot(&posture("gedan barai").unwrap());
        assert!(hl.y < 5.0 && hl.x > 10.0, "{hl}");
        let (_, _, _, tr) = hand_and_foot(&posture("mae geri").unwrap());
        assert!(tr.z > 60.0, "front kick {tr}");
        let (_, _, _, tr) = hand_and_foot(&posture("yoko geri").unwrap());
        assert!(tr.x < -50.0, "side kick to the right {tr}");
        let (hl, hr, _, _) = hand_and_foot(&posture("hikite").unwrap());
        assert!(hl.z > 0.0 && hl.y < 25.0 && hr.y < 25.0, "{hl} {hr}");
    }

    #[test]
    #[ignore]
    fn print_hands() {
        for n in POSTURE_NAMES {
            let (hl, hr, tl, tr) = hand_and_foot(&posture(n).unwrap());
            println!("{n:20} L {hl:5.1?} R {hr:5.1?} toes {tl:5.1?} {tr:5.1?}");
        }
    }

    #[test]
    fn words_are_shared() {
        let v = vocabulary();
        for w in [
            "chudan", "jodan", "gedan", "tsuki", "uke", "geri", "left", "right",
        ] {
            assert!(v.contains(&w));
            let users = POSTURE_NAMES
                .iter()
                .filter(|n| n.split(' ').any(|x| x == w))
                .count();
            assert!(users >= 2, "{w}");
        }
    }
}
