//! The node tree of a glTF document and the joints a take is made of.
//!
//! glTF stores children lists, not parents; a node listed by two parents and
//! a chain of parents that comes back to itself are refused (the tree would
//! have no order), and so is a chain deeper than [`MAX_NODE_DEPTH`]. Every walk
//! here is a loop over an explicit stack, never recursion.
//!
//! The joints of a take are the nodes of its skin (the skin with most joints
//! when there are several), or without a skin the nodes the animations drive,
//! together with all their ancestors: an ancestor's transform (Blender's
//! `Armature` with its scale or axis turn) moves every joint below it.

use super::container::invalid;
use crate::formats::limits::MAX_NODE_DEPTH;
use crate::formats::{FormatError, Pos};

/// The joints chosen from a document, parents first.
pub(super) struct JointTree {
    /// Node index of each joint.
    pub nodes: Vec<usize>,
    /// Parent joint of each joint; `None` for a root.
    pub parents: Vec<Option<usize>>,
}

/// Each node's parent, refusing a node with two parents, a cycle, or a chain
/// deeper than [`MAX_NODE_DEPTH`].
pub(super) fn parents(doc: &gltf::Document, file: &str) -> Result<Vec<Option<usize>>, FormatError> {
    let n = doc.nodes().len();
    let mut parent: Vec<Option<usize>> = vec![None; n];
    for node in doc.nodes() {
        for child in node.children() {
            let c = child.index();
            if c == node.index() {
                return Err(cycle(file, &[node.index()], doc));
            }
            if let Some(p) = parent[c] {
                return Err(invalid(
                    file,
                    "a node tree (each node the child of at most one node)",
                    format!(
                        "node {} a child of both node {p} and node {}",
                        label(doc, c),
                        node.index()
                    ),
                ));
            }
            parent[c] = Some(node.index());
        }
    }
    // Depth of every node, walking up; a walk longer than the node count
    // has met a cycle.
    let mut depth: Vec<Option<usize>> = vec![None; n];
    for start in 0..n {
        let mut chain = Vec::new();
        let mut at = Some(start);
        let base = loop {
            match at {
                None => break 0,
                Some(i) => {
                    if let Some(d) = depth[i] {
                        break d + 1;
                    }
                    if chain.len() > n {
                        let from = chain.len().saturating_sub(8);
                        return Err(cycle(file, &chain[from..], doc));
                    }
                    chain.push(i);
                    at = parent[i];
                }
            }
        };
        for (k, &i) in chain.iter().rev().enumerate() {
            let d = base + k;
            if d >= MAX_NODE_DEPTH {
                return Err(FormatError::Limit {
                    file: file.to_string(),
                    pos: Pos { line: 1, column: 1 },
                    limit: "max_node_depth",
                    max: MAX_NODE_DEPTH as u64,
                    found: d as u64 + 1,
                });
            }
            depth[i] = Some(d);
        }
    }
    Ok(parent)
}

fn label(doc: &gltf::Document, i: usize) -> String {
    match doc.nodes().nth(i).and_then(|n| n.name()) {
        Some(name) => format!("{i} `{name}`"),
        None => format!("{i}"),
    }
}

fn cycle(file: &str, chain: &[usize], doc: &gltf::Document) -> FormatError {
    let names: Vec<String> = chain.iter().map(|&i| label(doc, i)).collect();
    invalid(
        file,
        "a node tree without cycles",
        format!("a cycle of node parents through {}", names.join(" -> ")),
    )
}

/// The take's joints (see the module docs), in depth-first order from the
/// roots in node order, children in their listed order.
pub(super) fn joint_tree(
    doc: &gltf::Document,
    parent: &[Option<usize>],
    file: &str,
) -> Result<JointTree, FormatError> {
    let n = parent.len();
    let mut wanted = vec![false; n];
    let skin = doc
        .skins()
        .max_by_key(|s| (s.joints().len(), std::cmp::Reverse(s.index())));
    match skin {
        Some(s) if s.joints().len() > 0 => s.joints().for_each(|j| wanted[j.index()] = true),
        _ => {
            for a in doc.animations() {
                for c in a.channels() {
                    if c.target().property() != gltf::animation::Property::MorphTargetWeights {
                        wanted[c.target().node().index()] = true;
                    }
                }
            }
        }
    }
    // Ancestors (the parent table is acyclic, so each walk ends).
    for i in 0..n {
        if wanted[i] {
            let mut at = parent[i];
            while let Some(p) = at {
                if wanted[p] {
                    break;
                }
                wanted[p] = true;
                at = parent[p];
            }
        }
    }
    if !wanted.iter().any(|&w| w) {
        return Err(FormatError::Missing {
            file: file.to_string(),
            pos: Pos { line: 1, column: 1 },
            expected: "a skin or an animated node (a skeleton)".into(),
        });
    }
    let mut nodes = Vec::new();
    let mut parents = Vec::new();
    let mut joint_of = vec![usize::MAX; n];
    let mut stack: Vec<usize> = (0..n)
        .rev()
        .filter(|&i| wanted[i] && parent[i].is_none())
        .collect();
    let kids: Vec<Vec<usize>> = doc
        .nodes()
        .map(|nd| {
            nd.children()
                .map(|c| c.index())
                .filter(|&c| wanted[c])
                .collect()
        })
        .collect();
    while let Some(i) = stack.pop() {
        joint_of[i] = nodes.len();
        nodes.push(i);
        parents.push(parent[i].map(|p| joint_of[p]));
        stack.extend(kids[i].iter().rev());
    }
    Ok(JointTree { nodes, parents })
}
