//! A custom agent driving [`Env`] directly: a hand-written reactive controller (a Braitenberg-style
//! rule over the IR readings) instead of a learner, run for a few thousand steps on the paper map.
//!
//! `cargo run --release -p rlnn-core --example custom_agent [STEPS]` (default 5,000).

use rlnn_core::prelude::*;

/// Drive forward, veering away from whatever is near on one side; when something is near in
/// front, turn in place towards the freer side and keep turning that way until the way ahead is
/// clear (a fresh choice at every step would swing back and forth in a corner).
struct Reactive {
    /// A reading below this (1 = nothing in range) counts as near.
    near: Real,
    /// The way it is turning in place, if it is.
    turning: Option<Action>,
}

impl Reactive {
    /// The action for readings in the default sensor layout: 0-2 face left, 3-5 right, 6-7 back.
    fn act(&mut self, obs: &[Real]) -> Action {
        let left = obs[0].min(obs[1]).min(obs[2]);
        let right = obs[3].min(obs[4]).min(obs[5]);
        let front = obs[1].min(obs[2]).min(obs[3]).min(obs[4]);
        if front < self.near {
            let away = if left < right {
                Action::RightRotation
            } else {
                Action::LeftRotation
            };
            return *self.turning.get_or_insert(away);
        }
        self.turning = None;
        if left < self.near {
            Action::RightForward
        } else if right < self.near {
            Action::LeftForward
        } else {
            Action::Forward
        }
    }
}

fn main() -> Result<()> {
    let steps: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(5_000);
    let (reward, collisions, forward) = drive(steps)?;
    println!(
        "{steps} steps: reward {reward:.1}, {collisions} collisions, {forward} moving forward"
    );
    Ok(())
}

/// Drive the reactive controller `steps` steps on the paper map; the total reward, the
/// collisions and the steps spent moving forward (not turning in place).
pub fn drive(steps: u64) -> Result<(Real, u64, u64)> {
    let map = Map::builtin("paper")?;
    let mut env = Env::new(&map, &EnvConfig::default())?;
    let mut agent = Reactive {
        near: 0.5,
        turning: None,
    };
    let mut obs = env.reset(Some(0)).to_vec();
    let (mut reward, mut collisions, mut forward) = (0.0, 0u64, 0u64);
    for _ in 0..steps {
        let action = agent.act(&obs);
        forward += matches!(
            action,
            Action::Forward | Action::LeftForward | Action::RightForward
        ) as u64;
        let (next, out) = env.step(action)?;
        obs.copy_from_slice(next);
        reward += out.reward;
        collisions += out.collided as u64;
    }
    Ok((reward, collisions, forward))
}
