//! Placing the body points by the skeleton's structure, whatever its joint names.
//!
//! Works on the rest pose (every rotation identity, joints at their offsets), in
//! file units and file axes, so it needs neither the unit nor the up axis:
//!
//! 1. **Legs**: the joint nearest the root (fewest joints away) with two mirrored chains leaving it in
//!    the same direction (similar reach, roughly parallel) and a third chain rising
//!    the other way is the pelvis; "up" is from the feet to the pelvis.
//! 2. **Spine**: the path from the pelvis to the highest joint above it.
//! 3. **Arms**: the two chains of similar length (along the bones, so any pose) that leave that path on opposite
//!    sides (side = along the hip-to-hip line).
//! 4. Along each leg: the hip starts the first long downward bone, the ankle is
//!    where the chain turns away from the shin or a short foot bone follows (or its leaf), the knee is the joint nearest the
//!    middle. Along each arm: shoulder, elbow and wrist are the three joints whose
//!    bone lengths best fit arm proportions (upper arm 1.12 forearms; upper arm
//!    0.36, forearm 0.32 of the leg), so clavicles, twist joints and fingers fall out. Above the arms: neck,
//!    head and head top.
//! 5. **Sides**: from names in any convention ([`names::side_of`]), else from the
//!    rest geometry (the toes point forward; left = up x forward).
//!
//! Leaf hands, feet and heads without End Sites (or with zero-length ones) get
//! their end point by extrapolation: the hand 0.07 m along the forearm, the head
//! top 0.10 m along the neck-to-head bone, the toe 0.128 m forward and down from
//! the ankle. Joints named as fingers, face, twist or helper joints are never
//! taken for body points other than the hand end.

use super::Skeleton;
use super::body_map::PointSource;
use super::names::{self, Side};
use super::standard_body::{N_POINTS, Point};
use glam::{DQuat, DVec3};

/// Why the structure did not give a human body: which chain was not found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{chain}: {reason}")]
pub struct StructuralError {
    /// The chain not found (`legs`, `spine`, `arms`, `left arm`, `head`, `sides`, ...).
    pub chain: String,
    /// What was looked for.
    pub reason: String,
}

fn err(chain: &str, reason: impl Into<String>) -> StructuralError {
    StructuralError {
        chain: chain.to_string(),
        reason: reason.into(),
    }
}

/// Rest-pose global positions (file units, root at its offset).
pub fn rest_positions(sk: &Skeleton) -> Vec<DVec3> {
    let mut p: Vec<DVec3> = Vec::with_capacity(sk.joints.len());
    for (i, j) in sk.joints.iter().enumerate() {
        let base = match j.parent {
            Some(pa) if pa < i => p[pa],
            _ => DVec3::ZERO,
        };
        p.push(base + j.offset);
    }
    p
}

struct Geo<'a> {
    sk: &'a Skeleton,
    p: Vec<DVec3>,
    /// Global orientation of each joint (world <- joint) in the pose analysed.
    rot: Vec<DQuat>,
    kids: Vec<Vec<usize>>,
    /// Descendant (or self) farthest from the joint.
    far: Vec<usize>,
    /// Distance to it.
    reach: Vec<f64>,
    /// Descendant (or self) at the longest path of bones from the joint: the
    /// chain's end whatever the pose (a folded arm's hand is not its farthest joint).
    deep: Vec<usize>,
    /// Path length of bones from the root (pose-invariant).
    cum: Vec<f64>,
    depth: Vec<usize>,
    /// Size of the body (file units), see [`Geo::new`].
    extent: f64,
    /// Positions closer than this count as one (file units).
    eps: f64,
}

impl<'a> Geo<'a> {
    fn new(sk: &'a Skeleton, p: Vec<DVec3>, rot: Vec<DQuat>) -> Self {
        let n = sk.joints.len();
        let mut kids = vec![Vec::new(); n];
        let mut depth = vec![0; n];
        for (i, j) in sk.joints.iter().enumerate() {
            if let Some(pa) = j.parent.filter(|&pa| pa < i) {
                kids[pa].push(i);
                depth[i] = depth[pa] + 1;
            }
        }
        // Each joint's farthest descendant: exact among the descendants at
        // most REACH_LEVELS joints below it (every body's limbs, fingers
        // included), then, for longer chains, the farthest of its children's
        // farthest (one pass from the last joint up), so the cost is
        // O(REACH_LEVELS x n) rather than O(n x depth).
        let mut far: Vec<usize> = (0..n).collect();
        let mut reach = vec![0.0f64; n];
        for d in 0..n {
            let mut a = sk.joints[d].parent;
            let mut levels = 0;
            while let Some(ai) = a {
                if ai >= n || levels >= REACH_LEVELS {
                    break;
                }
                let r = (p[d] - p[ai]).length();
                if r > reach[ai] {
                    reach[ai] = r;
                    far[ai] = d;
                }
                a = sk.joints[ai].parent.filter(|&x| x < ai);
                levels += 1;
            }
        }
        for d in (0..n).rev() {
            if let Some(pa) = sk.joints[d].parent.filter(|&x| x < d) {
                let r = (p[far[d]] - p[pa]).length();
                if r > reach[pa] {
                    reach[pa] = r;
                    far[pa] = far[d];
                }
            }
        }
        // Path length of bones from the root, pose-invariant.
        let mut cum = vec![0.0f64; n];
        for i in 0..n {
            if let Some(pa) = sk.joints[i].parent.filter(|&pa| pa < i) {
                cum[i] = cum[pa] + (p[i] - p[pa]).length();
            }
        }
        // The deepest descendant is the one of greatest `cum`: children come
        // after their parents, so one pass from the last joint up gives it.
        // (Ties go to the lowest index, as a walk from the first joint would.)
        let mut deep: Vec<usize> = (0..n).collect();
        for d in (0..n).rev() {
            if let Some(pa) = sk.joints[d].parent.filter(|&x| x < d) {
                let (a, b) = (deep[pa], deep[d]);
                if cum[b] > cum[a] || (cum[b] == cum[a] && b < a && a != pa) {
                    deep[pa] = b;
                }
            }
        }
        // The body's size: the reach from its first branching joint, not from
        // the root, which some exporters (Bandai's `joint_Root`) leave on the
        // floor at the origin while the body runs metres away from it.
        let hub = (0..n).find(|&j| kids[j].len() >= 2).unwrap_or(0);
        let extent = reach.get(hub).copied().unwrap_or(0.0);
        Geo {
            sk,
            p,
            rot,
            kids,
            far,
            reach,
            deep,
            cum,
            depth,
            extent,
            eps: extent * 1e-6 + 1e-12,
        }
    }

    fn name(&self, j: usize) -> &str {
        &self.sk.joints[j].name
    }

    /// Reach of child `c`'s chain measured from its parent `q`.
    fn chain_reach(&self, q: usize, c: usize) -> f64 {
        (self.p[c] - self.p[q]).length() + self.reach[c]
    }

    /// Length along the bones of child `c`'s longest chain, from its parent
    /// `q`: the same for both arms whatever the pose (a bent arm reaches less
    /// far than a straight one, but is as long).
    fn chain_length(&self, q: usize, c: usize) -> f64 {
        self.cum[self.deep[c]] - self.cum[q]
    }

    /// The path from `from` down to its descendant `to` (both included).
    fn path(&self, from: usize, to: usize) -> Vec<usize> {
        let mut out = vec![to];
        let mut cur = to;
        while cur != from {
            match self.sk.joints[cur].parent {
                Some(pa) if pa < cur => {
                    out.push(pa);
                    cur = pa;
                }
                _ => break,
            }
        }
        out.reverse();
        out
    }

    /// Drops joints at the same place as the one before (starting from `start`).
    fn distinct(&self, start: DVec3, path: &[usize]) -> Vec<usize> {
        let mut prev = start;
        let mut out = Vec::new();
        for &j in path {
            if (self.p[j] - prev).length() > self.eps {
                out.push(j);
                prev = self.p[j];
            }
        }
        out
    }

    fn descendants(&self, j: usize) -> Vec<usize> {
        let mut out = vec![j];
        let mut k = 0;
        while k < out.len() {
            out.extend(self.kids[out[k]].iter().copied());
            k += 1;
        }
        out
    }
}

struct Leg {
    chain: Vec<usize>,
    hip: usize,
    knee: usize,
    ankle: usize,
    toe: Option<usize>,
}

struct Arm {
    chain: Vec<usize>,
    shoulder: usize,
    elbow: usize,
    wrist: usize,
    hand: Option<usize>,
}

fn unit(v: DVec3) -> DVec3 {
    v.normalize_or_zero()
}

fn parse_leg(g: &Geo<'_>, hub: usize, child: usize, up: DVec3) -> Result<Leg, StructuralError> {
    let full = g.path(child, g.deep[child]);
    let path = g.distinct(g.p[hub], &full);
    let total: f64 = path
        .windows(2)
        .map(|w| (g.p[w[1]] - g.p[w[0]]).length())
        .sum();
    let down = -up;
    // The thigh: the first long bone going down, within 72 degrees so that a
    // thigh swung forward in a stride still counts (a sideways hip bone does not).
    let hi = (0..path.len().saturating_sub(1))
        .find(|&i| {
            let s = g.p[path[i + 1]] - g.p[path[i]];
            s.length() > 0.1 * total && unit(s).dot(down) > 0.3
        })
        .ok_or_else(|| err("leg", "no long downward thigh bone below the pelvis"))?;
    let mut ak = path.len() - 1;
    // The ankle: where the chain turns (by more than 60 degrees from the
    // shin, whatever the pose), or where a short foot bone follows the long shin.
    for k in hi + 2..path.len().saturating_sub(1) {
        let next = g.p[path[k + 1]] - g.p[path[k]];
        let prev_bone = g.p[path[k]] - g.p[path[k - 1]];
        let prev = prev_bone.length();
        if unit(next).dot(unit(prev_bone)) < 0.5 || next.length() < 0.45 * prev {
            ak = k;
            break;
        }
    }
    if ak < hi + 2 {
        return Err(err("leg", "no knee between hip and ankle"));
    }
    let (hip, ankle) = (path[hi], path[ak]);
    let mid = 0.5 * (g.p[hip] + g.p[ankle]);
    let between: Vec<usize> = path[hi + 1..ak].to_vec();
    let plain: Vec<usize> = between
        .iter()
        .copied()
        .filter(|&j| !names::is_helper(g.name(j)))
        .collect();
    let pool = if plain.is_empty() { &between } else { &plain };
    let knee = pool
        .iter()
        .copied()
        .min_by(|&a, &b| (g.p[a] - mid).length().total_cmp(&(g.p[b] - mid).length()))
        .ok_or_else(|| err("leg", "no knee between hip and ankle"))?;
    let thigh = (g.p[knee] - g.p[hip]).length();
    let shin = (g.p[ankle] - g.p[knee]).length();
    if !(0.4..2.5).contains(&(thigh / shin.max(g.eps))) {
        return Err(err(
            "leg",
            format!("thigh and shin lengths {thigh:.3} and {shin:.3} are not a leg's"),
        ));
    }
    Ok(Leg {
        chain: full,
        hip,
        knee,
        ankle,
        toe: path.get(ak + 1).copied(),
    })
}

fn parse_arm(g: &Geo<'_>, hub: usize, child: usize, leg: f64) -> Result<Arm, StructuralError> {
    let full = g.path(child, g.deep[child]);
    let path = g.distinct(g.p[hub], &full);
    let usable: Vec<usize> = path
        .iter()
        .copied()
        .filter(|&j| !names::is_helper(g.name(j)) && !names::is_finger(g.name(j)))
        .collect();
    if usable.len() > MAX_ARM_JOINTS {
        return Err(err(
            "arm",
            format!(
                "{} joints along the chain, more than an arm's {MAX_ARM_JOINTS}",
                usable.len()
            ),
        ));
    }
    let (upper, fore) = (0.362 * leg, 0.323 * leg);
    let mut best: Option<(f64, usize, usize, usize)> = None;
    for a in 0..usable.len() {
        for b in a + 1..usable.len() {
            for c in b + 1..usable.len() {
                let (s, e, w) = (usable[a], usable[b], usable[c]);
                // Along the bones, so that a bent arm measures as a straight one.
                let d1 = g.cum[e] - g.cum[s];
                let d2 = g.cum[w] - g.cum[e];
                if d1 <= g.eps || d2 <= g.eps {
                    continue;
                }
                // The upper-arm/forearm ratio (1.12 in H-Anim) weighs most: it
                // tells a short clavicle plus upper arm from the upper arm alone.
                let cost = 2.0 * (d1 / d2 / 1.12).ln().abs()
                    + 0.5 * ((d1 / upper).ln().abs() + (d2 / fore).ln().abs());
                if best.is_none_or(|b| cost < b.0) {
                    best = Some((cost, s, e, w));
                }
            }
        }
    }
    let (cost, shoulder, elbow, wrist) =
        best.ok_or_else(|| err("arm", "fewer than three joints (shoulder, elbow, wrist)"))?;
    if cost > 1.4 {
        return Err(err(
            "arm",
            "no shoulder-elbow-wrist joints with the proportions of an arm",
        ));
    }
    // The hand end: a middle-finger joint below the wrist, else the next joint on
    // the chain when it is hand-sized, else none (extrapolated).
    let forearm = (g.p[wrist] - g.p[elbow]).length();
    let below = g.descendants(wrist);
    let middle = below.iter().copied().skip(1).find(|&j| {
        let f = g.name(j).to_lowercase();
        (f.contains("middle") || f.contains("mid")) && (g.p[j] - g.p[wrist]).length() > g.eps
    });
    let wi = path.iter().position(|&j| j == wrist).unwrap_or(path.len());
    let next = path
        .get(wi + 1)
        .copied()
        .filter(|&j| (g.p[j] - g.p[wrist]).length() < 0.8 * forearm);
    Ok(Arm {
        chain: full,
        shoulder,
        elbow,
        wrist,
        hand: middle.or(next),
    })
}

fn side_votes(g: &Geo<'_>, chains: &[&[usize]]) -> i32 {
    let mut v = 0;
    for c in chains {
        for &j in c.iter() {
            match names::side_of(g.name(j)) {
                Some(Side::Left) => v += 1,
                Some(Side::Right) => v -= 1,
                None => {}
            }
        }
    }
    v
}

/// Most joints the mapper takes: the readers' joint limit
/// (`Limits::max_joints` of the readers, End Sites included, times two for
/// the ASF's End Sites). Its cost is O(n log n) in joints: each joint's
/// reach looks at most [`REACH_LEVELS`] levels down, each hub compares at
/// most [`MAX_BRANCHES`] branches, at most [`MAX_HUBS`] hubs are tried.
pub const MAX_JOINTS: usize = 8192;

/// Levels below a joint among which its farthest descendant is found
/// exactly (see [`Geo::new`]); deeper chains than any body's.
const REACH_LEVELS: usize = 64;

/// Most branches of one joint compared as legs, spine or arms: those of the
/// longest reach. A body's limbs are the longest chains at its hubs; without
/// the cap a joint with n children costs n³ comparisons.
const MAX_BRANCHES: usize = 16;

/// Most joints with three long branches tried as the pelvis (nearest the
/// root first).
const MAX_HUBS: usize = 64;

/// Most distinct joints along one arm chain: more is no arm (an arm is a
/// clavicle, shoulder, elbow, wrist, twist joints and a finger chain), and the
/// shoulder-elbow-wrist fit is cubic in them.
const MAX_ARM_JOINTS: usize = 64;

/// Keeps the `keep` entries of `v` (joint indices in increasing order) of
/// greatest `key` (ties to the lower index), still in increasing order, so
/// that the pairs are compared in the same order with or without the cap.
fn longest_first(v: &mut Vec<usize>, keep: usize, key: impl Fn(usize) -> f64) {
    if v.len() <= keep {
        return;
    }
    v.sort_by(|&a, &b| key(b).total_cmp(&key(a)).then(a.cmp(&b)));
    v.truncate(keep);
    v.sort_unstable();
}

/// Finds the legs' hub, the two leg children and "up" (file axes).
fn find_legs(g: &Geo<'_>) -> Result<(usize, usize, usize, DVec3, usize), StructuralError> {
    let extent = g.extent;
    let mut order: Vec<usize> = (0..g.sk.joints.len()).collect();
    order.sort_by_key(|&j| g.depth[j]);
    let mut hubs_tried = 0;
    for &j in &order {
        let mut sig: Vec<usize> = g.kids[j]
            .iter()
            .copied()
            .filter(|&c| g.chain_reach(j, c) > 0.2 * extent)
            .collect();
        if sig.len() < 3 {
            continue;
        }
        hubs_tried += 1;
        if hubs_tried > MAX_HUBS {
            break;
        }
        longest_first(&mut sig, MAX_BRANCHES, |c| g.chain_reach(j, c));
        // Each branch's joints, once per hub rather than once per pair.
        let below: Vec<Vec<usize>> = sig.iter().map(|&s| g.descendants(s)).collect();
        let mut best: Option<(f64, usize, usize, DVec3, usize)> = None;
        for (x, &a) in sig.iter().enumerate() {
            for &b in &sig[x + 1..] {
                let ea = g.p[g.far[a]] - g.p[j];
                let eb = g.p[g.far[b]] - g.p[j];
                let (la, lb) = (ea.length(), eb.length());
                // Mirrored: as long along the bones (a bent knee in a stride
                // shortens the reach, not the leg) and roughly parallel.
                let (ca, cb) = (g.chain_length(j, a), g.chain_length(j, b));
                if ca.max(cb) > 1.25 * ca.min(cb) || unit(ea).dot(unit(eb)) < 0.5 {
                    continue;
                }
                let up = unit(-(ea + eb));
                // A third chain must rise the other way: the spine.
                let spine = sig
                    .iter()
                    .copied()
                    .zip(&below)
                    .filter(|&(s, _)| s != a && s != b)
                    .map(|(s, joints)| {
                        let top = joints
                            .iter()
                            .copied()
                            .max_by(|&u, &v| {
                                (g.p[u] - g.p[j])
                                    .dot(up)
                                    .total_cmp(&(g.p[v] - g.p[j]).dot(up))
                            })
                            .unwrap_or(s);
                        (s, unit(g.p[top] - g.p[j]).dot(up))
                    })
                    .max_by(|u, v| u.1.total_cmp(&v.1));
                if let Some((s, rise)) = spine
                    && rise > 0.6
                    && best.is_none_or(|b| la + lb > b.0)
                {
                    best = Some((la + lb, a, b, up, s));
                }
            }
        }
        if let Some((_, a, b, up, s)) = best {
            return Ok((j, a, b, up, s));
        }
    }
    Err(err(
        "legs",
        "no joint has two mirrored chains going one way and a spine rising the other",
    ))
}

/// Places every body point in `sk` by structure in its rest pose; see the module docs.
pub fn map_structure(sk: &Skeleton) -> Result<[PointSource; N_POINTS], StructuralError> {
    let n = sk.joints.len();
    map_posed(sk, rest_positions(sk), vec![DQuat::IDENTITY; n])
}

/// Places every body point by structure in one pose: global joint positions
/// (any unit) and orientations (world <- joint). For rigs whose rest pose (all
/// rotations zero) is no posture at all, e.g. bones along each joint's local x
/// axis, a frame of the take shows the body instead. Extrapolation axes are
/// returned in the joints' local frames, so they hold for every frame.
pub fn map_posed(
    sk: &Skeleton,
    positions: Vec<DVec3>,
    orientations: Vec<DQuat>,
) -> Result<[PointSource; N_POINTS], StructuralError> {
    let n = sk.joints.len();
    if n > MAX_JOINTS {
        return Err(err(
            "skeleton",
            format!("{n} joints, more than the mapper's limit of {MAX_JOINTS}"),
        ));
    }
    if n < 12 {
        return Err(err(
            "skeleton",
            format!("only {n} joints; a body needs two legs, two arms, a spine and a head"),
        ));
    }
    if positions.len() != n || orientations.len() != n {
        return Err(err("skeleton", "pose does not match the skeleton"));
    }
    let g = Geo::new(sk, positions, orientations);
    if !(g.extent.is_finite() && g.extent > 0.0) {
        return Err(err("skeleton", "the rest pose has no extent"));
    }
    let (pelvis, la, lb, up, spine_child) = find_legs(&g)?;
    let leg_a = parse_leg(&g, pelvis, la, up)?;
    let leg_b = parse_leg(&g, pelvis, lb, up)?;
    let leg_len =
        |l: &Leg| (g.p[l.knee] - g.p[l.hip]).length() + (g.p[l.ankle] - g.p[l.knee]).length();
    let leg = 0.5 * (leg_len(&leg_a) + leg_len(&leg_b));
    let lat = {
        let d = g.p[leg_a.hip] - g.p[leg_b.hip];
        unit(d - up * d.dot(up))
    };
    if lat == DVec3::ZERO {
        return Err(err("legs", "both hips at one place"));
    }
    // Spine: walk up from the pelvis; the first joint with a mirrored pair of
    // chains on opposite sides carries the arms, the walk goes on into the head.
    let side_of_chain = |q: usize, c: usize| {
        // From the arm's root (clavicle and shoulder), which stays lateral in any
        // pose, unlike the hand.
        let chain = g.distinct(g.p[q], &g.path(c, g.deep[c]));
        let root: DVec3 =
            chain.iter().take(2).map(|&j| g.p[j]).sum::<DVec3>() / chain.len().clamp(1, 2) as f64;
        (root - g.p[q]).dot(lat)
    };
    let mut spine: Vec<usize> = Vec::new();
    let mut arms: Option<(usize, usize, usize)> = None; // (hub, +lat child, -lat child)
    let mut q = spine_child;
    let mut guard = 0;
    loop {
        spine.push(q);
        guard += 1;
        let kids: Vec<usize> = g.kids[q]
            .iter()
            .copied()
            .filter(|&c| !names::is_face(g.name(c)))
            .collect();
        if kids.is_empty() || guard > n {
            break;
        }
        if arms.is_none() {
            // Arms compared by their length along the bones, so that arms
            // bent differently (a run's swing) still pair up.
            let mut sig: Vec<usize> = kids
                .iter()
                .copied()
                .filter(|&c| g.chain_length(q, c) > 0.4 * leg)
                .collect();
            longest_first(&mut sig, MAX_BRANCHES, |c| g.chain_length(q, c));
            let sides: Vec<f64> = sig.iter().map(|&c| side_of_chain(q, c)).collect();
            let mut best: Option<(f64, usize, usize)> = None;
            for (&a, &sa) in sig.iter().zip(&sides) {
                for (&b, &sb) in sig.iter().zip(&sides) {
                    let (ra, rb) = (g.chain_length(q, a), g.chain_length(q, b));
                    if a == b || ra.max(rb) > 1.3 * ra.min(rb) {
                        continue;
                    }
                    if sa > 0.0 && sb < 0.0 && best.is_none_or(|x| ra.min(rb) > x.0) {
                        best = Some((ra.min(rb), a, b));
                    }
                }
            }
            if let Some((_, a, b)) = best {
                arms = Some((q, a, b));
                let rest: Vec<usize> = kids.iter().copied().filter(|&c| c != a && c != b).collect();
                match rest
                    .iter()
                    .copied()
                    .max_by(|&u, &v| g.chain_reach(q, u).total_cmp(&g.chain_reach(q, v)))
                {
                    Some(c) => {
                        q = c;
                        continue;
                    }
                    None => break,
                }
            }
        }
        // Go on along the longest chain (towards the head).
        q = match kids
            .iter()
            .copied()
            .filter(|&c| arms.is_some() || !names::is_helper(g.name(c)) || kids.len() == 1)
            .max_by(|&u, &v| g.chain_reach(q, u).total_cmp(&g.chain_reach(q, v)))
        {
            Some(c) => c,
            None => break,
        };
    }
    let (qa, ca, cb) = arms.ok_or_else(|| {
        err(
            "arms",
            "no pair of mirrored chains leaves the spine sideways",
        )
    })?;
    let qb = qa;
    let top = *spine.last().unwrap_or(&spine_child);
    let height = (g.p[top] - g.p[pelvis]).dot(up);
    if height < 0.25 * leg {
        return Err(err(
            "spine",
            "nothing rises above the pelvis by a quarter of a leg (not a standing body)",
        ));
    }
    let arm_a = parse_arm(&g, qa, ca, leg).map_err(|e| err("arm", e.reason))?;
    let arm_b = parse_arm(&g, qb, cb, leg).map_err(|e| err("arm", e.reason))?;
    // Head chain: the spine path above the arm hub.
    let hub_k = spine.iter().position(|&j| j == qa).unwrap_or(0);
    let hub = spine[hub_k];
    let above: Vec<usize> = g.distinct(g.p[hub], &spine[hub_k + 1..]);
    if above.is_empty() {
        return Err(err("head", "no joint above the arms"));
    }
    let last = *above.last().unwrap_or(&hub);
    let last_is_tip = sk.joints[last].is_end_site || names::is_tip(g.name(last));
    let (rest, top_src): (&[usize], Option<usize>) = if last_is_tip && above.len() >= 2 {
        (&above[..above.len() - 1], Some(last))
    } else {
        (&above[..], None)
    };
    let (neck, head) = match rest.len() {
        0 => return Err(err("head", "no head joint above the arms")),
        1 => (hub, rest[0]),
        k => (rest[0], rest[k - 1]),
    };
    if (g.p[head] - g.p[pelvis]).dot(up) < (g.p[arm_a.shoulder] - g.p[pelvis]).dot(up) - 0.1 * leg {
        return Err(err("head", "the head is below the shoulders"));
    }
    // Sides: names first, then the toes' forward direction.
    let va = side_votes(&g, &[&leg_a.chain, &arm_a.chain]);
    let vb = side_votes(&g, &[&leg_b.chain, &arm_b.chain]);
    let toes_fwd = {
        let mut f = DVec3::ZERO;
        for l in [&leg_a, &leg_b] {
            if let Some(t) = l.toe {
                let d = g.p[t] - g.p[l.ankle];
                f += unit(d - up * d.dot(up));
            }
        }
        unit(f)
    };
    let a_is_left = if va != vb {
        va > vb
    } else if toes_fwd != DVec3::ZERO {
        up.cross(toes_fwd).dot(lat) > 0.0
    } else {
        return Err(err(
            "sides",
            "cannot tell left from right: no side in the joint names and no toes",
        ));
    };
    let left_dir = if a_is_left { lat } else { -lat };
    let fwd = if toes_fwd != DVec3::ZERO {
        toes_fwd
    } else {
        left_dir.cross(up)
    };
    let (ll, rl, la_, ra) = if a_is_left {
        (&leg_a, &leg_b, &arm_a, &arm_b)
    } else {
        (&leg_b, &leg_a, &arm_b, &arm_a)
    };
    let ext = |joint: usize, dir: DVec3, m: f64| PointSource::Extrapolate {
        joint,
        axis: unit(g.rot[joint].inverse() * dir),
        length_m: m,
    };
    let toe = |l: &Leg| match l.toe {
        Some(t) => PointSource::Joint(t),
        None => ext(l.ankle, fwd * 0.12 - up * 0.045, 0.128),
    };
    // Along the incoming bone: the joint's own rest offset in its own frame, as
    // for zero-length End Sites (`body_map`); the pose's bone when it has none.
    let along = |joint: usize, dir: DVec3, m: f64| {
        let own = sk.joints[joint].offset;
        if own.length() > g.eps {
            PointSource::Extrapolate {
                joint,
                axis: unit(own),
                length_m: m,
            }
        } else {
            ext(joint, dir, m)
        }
    };
    let hand = |a: &Arm| match a.hand {
        Some(h) => PointSource::Joint(h),
        None => along(a.wrist, g.p[a.wrist] - g.p[a.elbow], 0.07),
    };
    let head_top = match top_src {
        Some(t) => PointSource::Joint(t),
        None => along(head, g.p[head] - g.p[neck], 0.10),
    };
    let mut out = [PointSource::Joint(pelvis); N_POINTS];
    use Point::*;
    let set = |out: &mut [PointSource; N_POINTS], p: Point, s: PointSource| out[p.index()] = s;
    set(&mut out, NeckBase, PointSource::Joint(neck));
    set(&mut out, Head, PointSource::Joint(head));
    set(&mut out, HeadTop, head_top);
    let joint = PointSource::Joint;
    let limbs = [
        (
            [RShoulder, RElbow, RWrist, RHand],
            [
                joint(ra.shoulder),
                joint(ra.elbow),
                joint(ra.wrist),
                hand(ra),
            ],
        ),
        (
            [LShoulder, LElbow, LWrist, LHand],
            [
                joint(la_.shoulder),
                joint(la_.elbow),
                joint(la_.wrist),
                hand(la_),
            ],
        ),
        (
            [RHip, RKnee, RAnkle, RToe],
            [joint(rl.hip), joint(rl.knee), joint(rl.ankle), toe(rl)],
        ),
        (
            [LHip, LKnee, LAnkle, LToe],
            [joint(ll.hip), joint(ll.knee), joint(ll.ankle), toe(ll)],
        ),
    ];
    for (points, sources) in limbs {
        for (p, src) in points.into_iter().zip(sources) {
            set(&mut out, p, src);
        }
    }
    Ok(out)
}
