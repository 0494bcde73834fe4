//! The tiers curriculum (`task.curriculum = "tiers"`): each epoch trains on one of the listed
//! `epoch_maps` of one navigation-suite tier, drawn from the run's map stream as the uniform
//! draw is, easy first; at an epoch's end the run moves up to the next tier that lists a room
//! when the success rate over the last `task.tiers.window` ended episodes reaches
//! `task.tiers.threshold`.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use super::config::ExperimentConfig;
use crate::task::{Curriculum, TiersConfig};
use crate::world::{Tier, nav_index};
use crate::{Real, Result, refuse_if};

/// The listed `epoch_maps` of each tier, in list order (a room listed twice is drawn twice
/// as often, as in the uniform draw).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TierRooms {
    /// Indexed by [`Tier::ALL`]'s order.
    rooms: [Vec<String>; 3],
}

impl TierRooms {
    /// `config.epoch_maps` by tier; a name that is no suite room is refused, naming it.
    pub fn of(config: &ExperimentConfig) -> Result<TierRooms> {
        let index = nav_index()?;
        let mut rooms: [Vec<String>; 3] = Default::default();
        for name in &config.epoch_maps {
            let entry = index.iter().find(|e| e.name == *name);
            refuse_if(entry.is_none(), "epoch_maps", || {
                format!(
                    "holds `{name}`, which is no suite room (rlnn maps --suite nav), so it has no \
                     tier for task.curriculum = \"tiers\""
                )
            })?;
            let tier = entry.expect("checked").difficulty.tier;
            rooms[position(tier)].push(name.clone());
        }
        Ok(TierRooms { rooms })
    }

    /// The listed rooms of `tier` (empty if none is listed).
    pub fn of_tier(&self, tier: Tier) -> &[String] {
        &self.rooms[position(tier)]
    }

    /// The easiest tier with a listed room.
    pub fn first(&self) -> Option<Tier> {
        Tier::ALL.into_iter().find(|t| !self.of_tier(*t).is_empty())
    }

    /// The next tier above `tier` with a listed room, if any.
    pub fn after(&self, tier: Tier) -> Option<Tier> {
        Tier::ALL
            .into_iter()
            .find(|t| *t > tier && !self.of_tier(*t).is_empty())
    }
}

fn position(tier: Tier) -> usize {
    Tier::ALL
        .iter()
        .position(|t| *t == tier)
        .expect("every tier is in ALL")
}

/// Where a curriculum run stands: what its checkpoint holds of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CurriculumState {
    /// The tier the next epoch trains on.
    pub tier: Tier,
    /// The last (up to `task.tiers.window`) episodes that ended on `tier`, oldest first: true
    /// for one that reached its goal.
    pub window: VecDeque<bool>,
    /// The tier each completed epoch trained on (`metrics.csv`'s `tier` column).
    pub epoch_tiers: Vec<Tier>,
}

impl CurriculumState {
    /// A fresh run's curriculum on `rooms`, at its easiest tier.
    pub fn new(rooms: &TierRooms) -> Option<CurriculumState> {
        Some(CurriculumState {
            tier: rooms.first()?,
            window: VecDeque::new(),
            epoch_tiers: Vec::new(),
        })
    }

    /// The success rate over the window once it holds `window` episodes; `None` before.
    pub fn success_rate(&self, window: usize) -> Option<Real> {
        // Divided in `Real`, so that 80 of 100 is exactly the threshold 0.8 as written.
        let successes = self.window.iter().filter(|r| **r).count();
        (self.window.len() >= window).then(|| successes as Real / self.window.len() as Real)
    }

    /// Ends an epoch that trained on `tier` and whose episodes ended as `reached` (in order):
    /// keeps its tier, slides the window over its episodes, and moves up a tier if the window
    /// passes the threshold (the new tier's window starts empty).
    pub fn end_epoch(&mut self, reached: &[bool], tiers: &TiersConfig, rooms: &TierRooms) {
        self.epoch_tiers.push(self.tier);
        for &r in reached {
            if self.window.len() == tiers.window {
                self.window.pop_front();
            }
            self.window.push_back(r);
        }
        let passed = self
            .success_rate(tiers.window)
            .is_some_and(|rate| rate >= tiers.threshold);
        if let (true, Some(next)) = (passed, rooms.after(self.tier)) {
            self.tier = next;
            self.window.clear();
        }
    }
}

impl ExperimentConfig {
    /// The listed rooms by tier under the tiers curriculum; `None` without it.
    pub fn tier_rooms(&self) -> Result<Option<TierRooms>> {
        match self.task.curriculum {
            Curriculum::None => Ok(None),
            Curriculum::Tiers => TierRooms::of(self).map(Some),
        }
    }

    /// The checks of a tiers curriculum, after `epoch_maps`' own.
    pub(super) fn check_curriculum(&self) -> Result<()> {
        if self.task.curriculum.is_none() {
            return Ok(());
        }
        refuse_if(!self.task.is_goal(), "task.curriculum", || {
            format!(
                "is \"tiers\", which moves up on the goal task's successes, but task.kind is \
                 \"{}\": set task.kind = \"goal\", or leave task.curriculum out",
                self.task.kind.name()
            )
        })?;
        refuse_if(self.epoch_maps.is_empty(), "task.curriculum", || {
            "is \"tiers\", which draws among the suite rooms of epoch_maps, but epoch_maps is \
             empty: list the rooms to train on (rlnn maps --suite nav)"
        })?;
        TierRooms::of(self).map(|_| ())
    }
}
