//! The bounded job queue: strict priorities, and round-robin between owners (API
//! keys) within a priority, so one busy client cannot starve the others.

use std::collections::{HashMap, VecDeque};
use uuid::Uuid;

/// Number of priority levels (0 = low, 1 = normal, 2 = high).
pub const PRIORITIES: usize = 3;

#[derive(Default)]
struct Level {
    /// Owners with waiting jobs, in turn order.
    turn: VecDeque<String>,
    jobs: HashMap<String, VecDeque<Uuid>>,
}

pub struct FairQueue {
    levels: [Level; PRIORITIES],
    len: usize,
    capacity: usize,
}

impl FairQueue {
    pub fn new(capacity: usize) -> Self {
        Self {
            levels: Default::default(),
            len: 0,
            capacity,
        }
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    pub fn is_full(&self) -> bool {
        self.len >= self.capacity
    }

    /// Adds a job; `force` admits it even when full (jobs recovered after a restart
    /// were accepted before and must not be dropped).
    pub fn push(&mut self, owner: &str, priority: usize, id: Uuid, force: bool) -> bool {
        if self.is_full() && !force {
            return false;
        }
        let level = &mut self.levels[priority.min(PRIORITIES - 1)];
        let q = level.jobs.entry(owner.to_string()).or_default();
        if q.is_empty() {
            level.turn.push_back(owner.to_string());
        }
        q.push_back(id);
        self.len += 1;
        true
    }

    /// The next job: highest priority first, owners taking turns within it.
    pub fn pop(&mut self) -> Option<Uuid> {
        for level in self.levels.iter_mut().rev() {
            let Some(owner) = level.turn.pop_front() else {
                continue;
            };
            let q = level
                .jobs
                .get_mut(&owner)
                .expect("an owner in turn has jobs");
            let id = q.pop_front().expect("an owner in turn has jobs");
            if q.is_empty() {
                level.jobs.remove(&owner);
            } else {
                level.turn.push_back(owner);
            }
            self.len -= 1;
            return Some(id);
        }
        None
    }

    /// Removes a waiting job (cancellation); false if it was not waiting.
    pub fn remove(&mut self, id: &Uuid) -> bool {
        for level in &mut self.levels {
            let mut emptied = None;
            let mut found = false;
            for (owner, q) in level.jobs.iter_mut() {
                if let Some(pos) = q.iter().position(|x| x == id) {
                    q.remove(pos);
                    found = true;
                    if q.is_empty() {
                        emptied = Some(owner.clone());
                    }
                    break;
                }
            }
            if let Some(owner) = emptied {
                level.jobs.remove(&owner);
                level.turn.retain(|o| o != &owner);
            }
            if found {
                self.len -= 1;
                return true;
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn priorities_then_owners_in_turn() {
        let mut q = FairQueue::new(10);
        let ids: Vec<Uuid> = (0..6).map(|_| Uuid::new_v4()).collect();
        // Owner a floods normal priority; b adds one; c adds a high one last.
        q.push("a", 1, ids[0], false);
        q.push("a", 1, ids[1], false);
        q.push("a", 1, ids[2], false);
        q.push("b", 1, ids[3], false);
        q.push("c", 2, ids[4], false);
        assert_eq!(q.pop(), Some(ids[4]));
        assert_eq!(q.pop(), Some(ids[0]));
        assert_eq!(
            q.pop(),
            Some(ids[3]),
            "b gets its turn before a's second job"
        );
        assert_eq!(q.pop(), Some(ids[1]));
        assert!(q.remove(&ids[2]));
        assert!(!q.remove(&ids[2]));
        assert_eq!(q.pop(), None);
        assert!(q.is_empty());
    }

    #[test]
    fn bounded_unless_forced() {
        let mut q = FairQueue::new(1);
        assert!(q.push("a", 1, Uuid::new_v4(), false));
        assert!(!q.push("a", 1, Uuid::new_v4(), false));
        assert!(q.push("a", 1, Uuid::new_v4(), true));
        assert_eq!(q.len(), 2);
    }
}
