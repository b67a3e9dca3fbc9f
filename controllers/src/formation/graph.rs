//! The undirected communication graph, oriented link by link (appendix A).

use serde::{Deserialize, Serialize};

/// Link `k`: `z_k = x_head - x_tail` (the tail has `d_ik = -1`, the head `+1`), gain `delta_k`.
/// Robot indices are 0-based here; files and logs count robots from 1.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Link {
    /// Robot at the negative end.
    pub tail: usize,
    /// Robot at the positive end.
    pub head: usize,
    /// `delta_k` (1/s, > 0).
    pub gain: f64,
}

/// Why a graph was refused.
#[derive(Clone, Debug, PartialEq)]
pub enum GraphError {
    /// A link names a robot that does not exist (link index, robot index 0-based).
    UnknownRobot {
        /// The link (0-based).
        link: usize,
        /// The robot it names (0-based).
        robot: usize,
    },
    /// A link joins a robot to itself.
    SelfLoop {
        /// The link (0-based).
        link: usize,
    },
    /// The same pair appears twice (both link indices).
    Duplicate {
        /// The first link of the pair (0-based).
        first: usize,
        /// The repeat (0-based).
        second: usize,
    },
    /// A gain is not a positive finite number.
    BadGain {
        /// The link (0-based).
        link: usize,
    },
    /// The graph is not connected: the robots (0-based) not reachable from robot 0.
    Disconnected {
        /// The robots robot 0 cannot reach (0-based).
        unreachable: Vec<usize>,
    },
}

impl std::fmt::Display for GraphError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::UnknownRobot { link, robot } => {
                write!(f, "link {} names robot {}, which does not exist", link + 1, robot + 1)
            }
            Self::SelfLoop { link } => write!(f, "link {} joins a robot to itself", link + 1),
            Self::Duplicate { first, second } => {
                write!(f, "links {} and {} join the same robots", first + 1, second + 1)
            }
            Self::BadGain { link } => write!(f, "link {} has a gain that is not a positive number", link + 1),
            Self::Disconnected { unreachable } => {
                let list: Vec<String> = unreachable.iter().map(|r| (r + 1).to_string()).collect();
                write!(
                    f,
                    "the formation graph is not connected: robot(s) {} cannot be reached from robot 1; add links to them",
                    list.join(", ")
                )
            }
        }
    }
}

impl std::error::Error for GraphError {}

/// A connected undirected graph of `robots` nodes with oriented links.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FormationGraph {
    robots: usize,
    links: Vec<Link>,
    /// The links of each robot in link order, built on first use, so that each of a
    /// large group's robots finds its own links in O(degree).
    #[serde(skip)]
    incident: std::sync::OnceLock<Vec<Vec<usize>>>,
}

impl PartialEq for FormationGraph {
    fn eq(&self, other: &Self) -> bool {
        self.robots == other.robots && self.links == other.links
    }
}

impl FormationGraph {
    /// Builds and checks a graph: every link valid, no duplicates, connected.
    pub fn new(robots: usize, links: Vec<Link>) -> Result<Self, GraphError> {
        // First link of each pair, so that large formations are checked in O(links).
        let mut first_of: std::collections::HashMap<(usize, usize), usize> =
            std::collections::HashMap::with_capacity(links.len());
        for (k, l) in links.iter().enumerate() {
            for robot in [l.tail, l.head] {
                if robot >= robots {
                    return Err(GraphError::UnknownRobot { link: k, robot });
                }
            }
            if l.tail == l.head {
                return Err(GraphError::SelfLoop { link: k });
            }
            if !(l.gain.is_finite() && l.gain > 0.0) {
                return Err(GraphError::BadGain { link: k });
            }
            let pair = (l.tail.min(l.head), l.tail.max(l.head));
            if let Some(&first) = first_of.get(&pair) {
                return Err(GraphError::Duplicate { first, second: k });
            }
            first_of.insert(pair, k);
        }
        let graph = Self {
            robots,
            links,
            incident: std::sync::OnceLock::new(),
        };
        let unreachable = graph.unreachable_from_first();
        if !unreachable.is_empty() {
            return Err(GraphError::Disconnected { unreachable });
        }
        Ok(graph)
    }

    /// A ring `1-2, 2-3, ..., N-1` with unit gains (thesis 4.6.1).
    pub fn ring(robots: usize) -> Result<Self, GraphError> {
        let links = (0..robots)
            .map(|i| Link {
                tail: i,
                head: (i + 1) % robots,
                gain: 1.0,
            })
            .collect();
        Self::new(robots, links)
    }

    /// Every pair linked, unit gains.
    pub fn complete(robots: usize) -> Result<Self, GraphError> {
        let mut links = Vec::new();
        for i in 0..robots {
            for j in i + 1..robots {
                links.push(Link {
                    tail: i,
                    head: j,
                    gain: 1.0,
                });
            }
        }
        Self::new(robots, links)
    }

    /// Indices of the links that touch `robot` (0-based), in link order; empty for a
    /// robot outside the graph.
    pub fn incident_links(&self, robot: usize) -> &[usize] {
        let incident = self.incident.get_or_init(|| {
            let mut incident = vec![Vec::new(); self.robots];
            for (k, l) in self.links.iter().enumerate() {
                for r in [l.tail, l.head] {
                    if let Some(list) = incident.get_mut(r) {
                        list.push(k);
                    }
                }
            }
            incident
        });
        incident.get(robot).map_or(&[], Vec::as_slice)
    }

    /// Number of robots `N`.
    pub fn robots(&self) -> usize {
        self.robots
    }

    /// The links, in order `k = 1..l`.
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// Breadth-first search from robot 0.
    fn unreachable_from_first(&self) -> Vec<usize> {
        if self.robots == 0 {
            return Vec::new();
        }
        let mut seen = vec![false; self.robots];
        let mut queue = vec![0];
        seen[0] = true;
        while let Some(n) = queue.pop() {
            for &k in self.incident_links(n) {
                let l = self.links[k];
                let other = if l.tail == n { l.head } else { l.tail };
                if !seen[other] {
                    seen[other] = true;
                    queue.push(other);
                }
            }
        }
        (0..self.robots).filter(|&i| !seen[i]).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disconnected_graph_names_the_unreachable_robots() {
        let links = vec![
            Link {
                tail: 0,
                head: 1,
                gain: 1.0,
            },
            Link {
                tail: 2,
                head: 3,
                gain: 1.0,
            },
        ];
        let err = FormationGraph::new(4, links).unwrap_err();
        assert_eq!(
            err,
            GraphError::Disconnected {
                unreachable: vec![2, 3]
            }
        );
        assert!(err.to_string().contains("robot(s) 3, 4"));
    }

    #[test]
    fn bad_links_are_refused() {
        let l = |t, h| Link {
            tail: t,
            head: h,
            gain: 1.0,
        };
        assert_eq!(
            FormationGraph::new(2, vec![l(0, 2)]),
            Err(GraphError::UnknownRobot { link: 0, robot: 2 })
        );
        assert_eq!(
            FormationGraph::new(2, vec![l(1, 1)]),
            Err(GraphError::SelfLoop { link: 0 })
        );
        assert_eq!(
            FormationGraph::new(2, vec![l(0, 1), l(1, 0)]),
            Err(GraphError::Duplicate { first: 0, second: 1 })
        );
        assert_eq!(
            FormationGraph::new(2, vec![Link { gain: -1.0, ..l(0, 1) }]),
            Err(GraphError::BadGain { link: 0 })
        );
    }

    #[test]
    fn ring_and_complete_have_expected_link_counts() {
        assert_eq!(FormationGraph::ring(4).unwrap().links().len(), 4);
        assert_eq!(FormationGraph::complete(5).unwrap().links().len(), 10);
    }
}
