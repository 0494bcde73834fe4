//! A custom agent driving [`Env`] directly: a hand-written reactive controller (a Braitenberg-style
//! rule over the IR readings) instead of a learner, run for a few thousand steps on the paper map.
//!
//! `cargo run --release -p rlnn-core --example custom_agent [STEPS]` (default 5,000).

use rlnn_core::prelude::*;

/// Turn away from the nearer side when anything is close in front, else drive forward.
struct Reactive {
    /// A reading below this (1 = nothing in range) counts as an obstacle ahead.
    near: Real,
}

impl Reactive {
    /// The action for readings in the default sensor layout: 0-2 face left, 3-5 right, 6-7 back.
    fn act(&self, obs: &[Real]) -> Action {
        let left = obs[0].min(obs[1]).min(obs[2]);
        let right = obs[3].min(obs[4]).min(obs[5]);
        let front = obs[2].min(obs[3]);
        if front < self.near {
            // Blocked ahead: rotate towards the freer side.
            if left < right {
                Action::RightRotation
            } else {
                Action::LeftRotation
            }
        } else if left < self.near {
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
    let (reward, collisions) = drive(steps)?;
    println!("{steps} steps: reward {reward:.1}, {collisions} collisions");
    Ok(())
}

/// Drive the reactive controller `steps` steps on the paper map; the total reward and the
/// collisions.
pub fn drive(steps: u64) -> Result<(Real, u64)> {
    let map = Map::builtin("paper")?;
    let mut env = Env::new(&map, &EnvConfig::default())?;
    let agent = Reactive { near: 0.6 };
    let mut obs = env.reset(Some(0)).to_vec();
    let (mut reward, mut collisions) = (0.0, 0u64);
    for _ in 0..steps {
        let (next, out) = env.step(agent.act(&obs));
        obs.copy_from_slice(next);
        reward += out.reward;
        collisions += out.collided as u64;
    }
    Ok((reward, collisions))
}
