//! The robot's actions: the paper's five motion patterns (the default), a list of named
//! wheel-speed pairs in their place, or two continuous numbers; and what a move pays, from the
//! classes of eq. 5. Every action becomes a [`Move`], wheel speeds held for one step, so one
//! step function serves them all.

use serde::{Deserialize, Serialize};

use super::reward::RewardConfig;
use crate::world::{Action, RobotConfig};
use crate::{Error, KeyDocs, Real, Result, refuse_if};

/// Discrete actions (a learner picks one by index) or continuous ones (two numbers).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, KeyDocs)]
#[serde(rename_all = "lowercase")]
pub enum ActionKind {
    /// The paper's five motion patterns [4.1], or the named pairs of `list`.
    #[default]
    Discrete,
    /// Two numbers in [-1, 1] per step, read as `mode` says.
    Continuous,
}

impl ActionKind {
    /// The name used in configs.
    pub fn name(self) -> &'static str {
        match self {
            ActionKind::Discrete => "discrete",
            ActionKind::Continuous => "continuous",
        }
    }
}

/// What a continuous action's two numbers are.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, KeyDocs)]
#[serde(rename_all = "lowercase")]
pub enum ContinuousMode {
    /// `[left, right]`: each wheel's speed as a share of `max_wheel_speed`.
    #[default]
    Wheels,
    /// `[forward, turn]`: the forward speed and the counter-clockwise turn rate, each as a share
    /// of the most the wheels give (see [`ActionKeys::mode`]).
    Unicycle,
}

impl ContinuousMode {
    /// The name used in configs.
    pub fn name(self) -> &'static str {
        match self {
            ContinuousMode::Wheels => "wheels",
            ContinuousMode::Unicycle => "unicycle",
        }
    }

    /// The names of the two numbers, in order.
    pub fn components(self) -> [&'static str; 2] {
        match self {
            ContinuousMode::Wheels => ["left", "right"],
            ContinuousMode::Unicycle => ["forward", "turn"],
        }
    }
}

/// One action of a custom discrete list: a name and the wheel speeds it holds for a step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NamedAction {
    /// What drawings, model files and `action_names` call it.
    pub name: String,
    /// Left wheel's angular speed, rad/s.
    pub left: Real,
    /// Right wheel's angular speed, rad/s.
    pub right: Real,
    /// What a move by it that does not collide pays; absent: its class's reward
    /// (`env.reward.forward` if it drives forward, `env.reward.rotation` otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reward: Option<Real>,
}

/// The default `max_wheel_speed`, rad/s: the paper's fastest wheel speed, FORWARD's 5 rad/s
/// [4.1, Figure 5b], so a full continuous command drives as fast as the discrete robot and a
/// step stays as short (5 cm, a tenth of the body).
pub const DEFAULT_MAX_WHEEL_SPEED: Real = 5.0;

/// The most actions a discrete list holds: a Q-learner compares one value per action, and
/// past a few dozen pairs the fitting model is a continuous action.
pub const MAX_DISCRETE_ACTIONS: usize = 64;

/// The `[env.actions]` table, resolved: the kind and its keys.
///
/// Under `kind = "discrete"` the continuous keys hold their defaults and a file may not give
/// them; under `kind = "continuous"` the other way round. The config written back holds only
/// the kind's keys ([`ActionKeys`]), and nothing at all at the default, so a run folder of the
/// paper's actions reads as it did before this table existed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ActionKeys", into = "ActionKeys")]
pub struct ActionConfig {
    /// Discrete or continuous.
    pub kind: ActionKind,
    /// Discrete: the named pairs that replace the paper's five patterns; empty: the five.
    pub list: Vec<NamedAction>,
    /// Continuous: what the two numbers are.
    pub mode: ContinuousMode,
    /// Continuous: the wheel speed in rad/s that a 1 stands for.
    pub max_wheel_speed: Real,
}

impl Default for ActionConfig {
    fn default() -> Self {
        ActionConfig {
            kind: ActionKind::Discrete,
            list: Vec::new(),
            mode: ContinuousMode::Wheels,
            max_wheel_speed: DEFAULT_MAX_WHEEL_SPEED,
        }
    }
}

/// The `[env.actions]` table as a file writes it: every key optional, only one kind's keys
/// allowed. [`ActionConfig`] reads and writes itself through this form; its fields' docs are
/// what `rlnn config` prints.
#[derive(Clone, Debug, Default, Serialize, Deserialize, KeyDocs)]
#[serde(deny_unknown_fields)]
pub struct ActionKeys {
    /// Actions: "discrete", the paper's five motion patterns or the pairs of `list` (absent),
    /// or "continuous", two numbers in [-1, 1] per step; in-process training needs discrete.
    ///
    /// Continuous actions serve outside learners (Gymnasium, `rlnn.VecEnv`, `rlnn.Env`); `rlnn
    /// train`, `rlnn.train` and sweeps refuse them. Each kind takes its own keys: `list` for
    /// discrete; `mode` and `max_wheel_speed` for continuous.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kind: Option<ActionKind>,
    /// Discrete: named wheel-speed pairs `{ name, left, right }` in rad/s, with an optional
    /// `reward`, replacing the five patterns (absent: the five, from env.robot.wheel_speeds).
    ///
    /// The learner's outputs and Gymnasium's `Discrete(n)` count the list. A pair whose forward
    /// speed `(left + right) / 2` is above zero is in eq. 5's forward class and pays
    /// `env.reward.forward`; any other (turning in place, reversing, standing) is in the
    /// rotation class and pays `env.reward.rotation`; its own `reward` overrides its class. The
    /// per-pattern keys `env.reward.right_forward` and the like name patterns the list replaces,
    /// so a config with a list refuses them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub list: Option<Vec<NamedAction>>,
    /// Continuous: "wheels", the numbers are [left, right] wheel speeds, or "unicycle",
    /// [forward, turn] (absent: "wheels"); values outside [-1, 1] are clipped, NaN refused.
    ///
    /// Wheels: `left = a[0] * max_wheel_speed`, `right = a[1] * max_wheel_speed`. Unicycle: the
    /// wheels are `(a[0] - a[1], a[0] + a[1]) * max_wheel_speed`, so `a[0] = 1` drives straight
    /// at full speed and `a[1] = 1` spins counter-clockwise in place with both wheels at full
    /// speed; where a wheel would pass full speed, both are scaled down together, which keeps
    /// the arc's curvature and slows along it. Clipping is what Stable-Baselines3 expects of an
    /// env whose action space is `Box(-1, 1)`; a NaN or infinite number is an error naming it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mode: Option<ContinuousMode>,
    /// Continuous: the wheel speed in rad/s that a 1 stands for (absent: 5, the paper's FORWARD
    /// speed [4.1]).
    ///
    /// The reward of a continuous move blends eq. 5's classes by its forward-speed share `s`,
    /// `(left + right) / (2 * max_wheel_speed)` floored at 0: `s * env.reward.forward +
    /// (1 - s) * env.reward.rotation`. Full speed straight pays what FORWARD pays, turning in
    /// place or reversing what a rotation pays, and a creeping spin little more, so spinning
    /// stays as unattractive as with the paper's actions.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_wheel_speed: Option<Real>,
}

impl KeyDocs for ActionConfig {
    fn key_docs() -> Vec<(String, &'static str)> {
        ActionKeys::key_docs()
    }
}

impl TryFrom<ActionKeys> for ActionConfig {
    type Error = String;

    /// The resolved actions of a table; a key of the other kind is refused by name.
    fn try_from(keys: ActionKeys) -> std::result::Result<ActionConfig, String> {
        let d = ActionConfig::default();
        let kind = keys.kind.unwrap_or_default();
        let foreign = match kind {
            ActionKind::Discrete => [
                ("mode", keys.mode.is_some()),
                ("max_wheel_speed", keys.max_wheel_speed.is_some()),
            ]
            .into_iter()
            .find(|(_, given)| *given),
            ActionKind::Continuous => Some(("list", keys.list.is_some())).filter(|(_, g)| *g),
        };
        if let Some((key, _)) = foreign {
            return Err(format!(
                "`{key}` is a {} action's key, refused under kind = \"{}\" (which takes {})",
                match kind {
                    ActionKind::Discrete => "continuous",
                    ActionKind::Continuous => "discrete",
                },
                kind.name(),
                match kind {
                    ActionKind::Discrete =>
                        "list; set kind = \"continuous\" for continuous actions",
                    ActionKind::Continuous => "mode and max_wheel_speed",
                }
            ));
        }
        if keys.list.as_ref().is_some_and(Vec::is_empty) {
            return Err(
                "`list` must hold at least one action; leave it out for the paper's five".into(),
            );
        }
        Ok(ActionConfig {
            kind,
            list: keys.list.unwrap_or_default(),
            mode: keys.mode.unwrap_or(d.mode),
            max_wheel_speed: keys.max_wheel_speed.unwrap_or(d.max_wheel_speed),
        })
    }
}

impl From<ActionConfig> for ActionKeys {
    /// Every key of the config's kind, resolved; the other kind's left out (and `kind` and an
    /// empty list too, so the paper's actions write nothing).
    fn from(c: ActionConfig) -> ActionKeys {
        match c.kind {
            ActionKind::Discrete => ActionKeys {
                list: (!c.list.is_empty()).then_some(c.list),
                ..ActionKeys::default()
            },
            ActionKind::Continuous => ActionKeys {
                kind: Some(ActionKind::Continuous),
                mode: Some(c.mode),
                max_wheel_speed: Some(c.max_wheel_speed),
                list: None,
            },
        }
    }
}

impl ActionConfig {
    /// Continuous actions of `mode` at the default `max_wheel_speed`.
    pub fn continuous(mode: ContinuousMode) -> ActionConfig {
        ActionConfig {
            kind: ActionKind::Continuous,
            mode,
            ..ActionConfig::default()
        }
    }

    /// Discrete actions of the named pairs `list`.
    pub fn discrete(list: Vec<NamedAction>) -> ActionConfig {
        ActionConfig {
            list,
            ..ActionConfig::default()
        }
    }

    /// The paper's five patterns: what a config without `[env.actions]` means (and writes).
    pub fn is_default(&self) -> bool {
        *self == ActionConfig::default()
    }

    /// Number of discrete actions (the learner's outputs); 0 under continuous.
    pub fn discrete_count(&self) -> usize {
        match self.kind {
            ActionKind::Continuous => 0,
            ActionKind::Discrete if self.list.is_empty() => Action::COUNT,
            ActionKind::Discrete => self.list.len(),
        }
    }

    /// Check every value of the config's kind against the robot that drives it; errors name
    /// the key under `prefix` (normally `env.actions`).
    pub fn validate(&self, prefix: &str, robot: &RobotConfig) -> Result<()> {
        match self.kind {
            ActionKind::Discrete => {
                let key = format!("{prefix}.list");
                refuse_if(self.list.len() > MAX_DISCRETE_ACTIONS, &key, || {
                    format!(
                        "holds {} actions, more than {MAX_DISCRETE_ACTIONS}; use kind = \"continuous\" for fine control",
                        self.list.len()
                    )
                })?;
                for (i, a) in self.list.iter().enumerate() {
                    let key = format!("{prefix}.list[{i}]");
                    refuse_if(a.name.trim().is_empty(), &key, || "needs a name")?;
                    if let Some(j) = self.list[..i].iter().position(|b| b.name == a.name) {
                        return Err(Error::config(
                            key,
                            format!("is named {:?}, as list[{j}] is; names must differ", a.name),
                        ));
                    }
                    robot.check_wheels(&key, &a.name, [a.left, a.right])?;
                    if let Some(r) = a.reward {
                        refuse_if(!r.is_finite(), format!("{key}.reward"), || {
                            format!("must be finite, got {r}")
                        })?;
                    }
                }
                Ok(())
            }
            ActionKind::Continuous => {
                let key = format!("{prefix}.max_wheel_speed");
                let max = self.max_wheel_speed;
                refuse_if(!(max.is_finite() && max > 0.0), &key, || {
                    format!("must be a positive finite number of rad/s, got {max}")
                })?;
                robot.check_wheels(&key, "full speed", [max, max])
            }
        }
    }
}

/// What a robot drives for one step: the wheel speeds it holds, and what a move by them that
/// does not collide pays.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Move {
    /// `[left, right]` wheel angular speeds, rad/s.
    pub wheels: [Real; 2],
    /// The reward of the move when it does not collide.
    pub reward: Real,
    /// Whether it is in eq. 5's forward class (what the forward share of the metrics counts).
    pub forward: bool,
    /// Which action it is, as `env.observation.last_action` shows it.
    pub taken: Taken,
}

/// Which action a [`Move`] is: what the observation's last-action entries hold after it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Taken {
    /// Discrete action `index`: a 1 in its entry, 0 in the others.
    Index(usize),
    /// Two continuous numbers, as clipped to [-1, 1].
    Continuous([Real; 2]),
}

impl Taken {
    /// Write the last-action entries `out` (as many as the actions: one per discrete action,
    /// or two); `None`, no action yet (a reset, a return to a start), writes 0s.
    pub fn write(taken: Option<Taken>, out: &mut [Real]) {
        out.fill(0.0);
        match taken {
            Some(Taken::Index(i)) => {
                if let Some(slot) = out.get_mut(i) {
                    *slot = 1.0;
                }
            }
            Some(Taken::Continuous(v)) => {
                for (slot, x) in out.iter_mut().zip(v) {
                    *slot = x;
                }
            }
            None => {}
        }
    }
}

/// An env's actions, resolved from its config: the [`Move`] of each action index, or of two
/// continuous numbers.
#[derive(Clone, Debug, PartialEq)]
pub struct ActionSpace {
    kind: ActionKind,
    names: Vec<String>,
    moves: Vec<Move>,
    paper: [Move; Action::COUNT],
    mode: ContinuousMode,
    max_wheel_speed: Real,
    forward_reward: Real,
    rotation_reward: Real,
}

impl ActionSpace {
    /// The actions of `config`, `robot` and `reward` (validated).
    pub fn new(config: &ActionConfig, robot: &RobotConfig, reward: &RewardConfig) -> ActionSpace {
        let paper = Action::ALL.map(|a| Move {
            wheels: robot.wheel_speeds.of(a),
            reward: reward.of(a),
            forward: a.is_forward(),
            taken: Taken::Index(a.index()),
        });
        let (names, moves) = match config.kind {
            ActionKind::Continuous => (Vec::new(), Vec::new()),
            ActionKind::Discrete if config.list.is_empty() => (
                Action::ALL.iter().map(|a| a.name().to_string()).collect(),
                paper.to_vec(),
            ),
            ActionKind::Discrete => config
                .list
                .iter()
                .enumerate()
                .map(|(i, a)| {
                    let forward = a.left + a.right > 0.0;
                    let class = if forward {
                        reward.forward
                    } else {
                        reward.rotation
                    };
                    let m = Move {
                        wheels: [a.left, a.right],
                        reward: a.reward.unwrap_or(class),
                        forward,
                        taken: Taken::Index(i),
                    };
                    (a.name.clone(), m)
                })
                .unzip(),
        };
        ActionSpace {
            kind: config.kind,
            names,
            moves,
            paper,
            mode: config.mode,
            max_wheel_speed: config.max_wheel_speed,
            forward_reward: reward.forward,
            rotation_reward: reward.rotation,
        }
    }

    /// Discrete or continuous.
    pub fn kind(&self) -> ActionKind {
        self.kind
    }

    /// Continuous: what the two numbers are.
    pub fn mode(&self) -> ContinuousMode {
        self.mode
    }

    /// Continuous: the wheel speed in rad/s that a 1 stands for.
    pub fn max_wheel_speed(&self) -> Real {
        self.max_wheel_speed
    }

    /// Number of discrete actions; 0 under continuous.
    pub fn len(&self) -> usize {
        self.moves.len()
    }

    /// Whether there are no discrete actions (continuous actions).
    pub fn is_empty(&self) -> bool {
        self.moves.is_empty()
    }

    /// The discrete actions' names, in index order (empty under continuous).
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The discrete actions' moves, in index order (empty under continuous).
    pub fn moves(&self) -> &[Move] {
        &self.moves
    }

    /// The move of the paper's pattern `action`, whatever the actions of the config: its wheel
    /// speeds from `env.robot.wheel_speeds` and its reward of eq. 5 (what a continuous command
    /// of the same wheels drives). To step by a pattern, see [`ActionSpace::of_pattern`].
    pub fn paper(&self, action: Action) -> Move {
        self.paper[action.index()]
    }

    /// The move of the discrete action named as the paper's pattern `action`: the pattern
    /// itself under the paper's five, the list's action of its name (`"FORWARD"`, ...) under
    /// `env.actions.list`, so that stepping by a pattern and by its index in the actions are
    /// one step. A list without that name, or continuous actions, is an error naming the
    /// pattern.
    pub fn of_pattern(&self, action: Action) -> Result<Move> {
        let name = action.name();
        if self.kind == ActionKind::Continuous {
            return Err(Error::InvalidArgument(format!(
                "action {name} is a discrete pattern, but env.actions.kind is \"continuous\": give two numbers in [-1, 1] ({})",
                self.mode.components().join(", ")
            )));
        }
        let index = self.names.iter().position(|n| n == name).ok_or_else(|| {
            Error::InvalidArgument(format!(
                "action {name} is not in env.actions.list ({}): step by an index 0..={}",
                self.names.join(", "),
                self.moves.len() - 1
            ))
        })?;
        Ok(self.moves[index])
    }

    /// The move of discrete action `index`, or an error naming the valid range.
    pub fn of_index(&self, index: usize) -> Result<Move> {
        if self.kind == ActionKind::Continuous {
            return Err(Error::InvalidArgument(format!(
                "action {index} is an index, but env.actions.kind is \"continuous\": give two numbers in [-1, 1] ({})",
                self.mode.components().join(", ")
            )));
        }
        self.moves.get(index).copied().ok_or_else(|| {
            Error::InvalidArgument(format!(
                "action {index} is out of range: actions are 0..={} ({})",
                self.moves.len() - 1,
                self.names.join(", ")
            ))
        })
    }

    /// The move of continuous action `action`, each number clipped to [-1, 1]; a NaN or an
    /// infinite number is an error naming it.
    pub fn of_continuous(&self, action: [Real; 2]) -> Result<Move> {
        if self.kind == ActionKind::Discrete {
            return Err(Error::InvalidArgument(format!(
                "action {action:?} is continuous, but env.actions.kind is \"discrete\": give an action index 0..={}",
                self.moves.len() - 1
            )));
        }
        let names = self.mode.components();
        if let Some(i) = action.iter().position(|v| !v.is_finite()) {
            return Err(Error::InvalidArgument(format!(
                "continuous action [{}, {}]: {} is {}; give finite numbers in [-1, 1]",
                action[0], action[1], names[i], action[i]
            )));
        }
        let [a, b] = action.map(|v| v.clamp(-1.0, 1.0));
        let [left, right] = match self.mode {
            ContinuousMode::Wheels => [a, b],
            ContinuousMode::Unicycle => {
                let (left, right) = (a - b, a + b);
                let over = left.abs().max(right.abs());
                if over > 1.0 {
                    [left / over, right / over]
                } else {
                    [left, right]
                }
            }
        };
        let share = ((left + right) * 0.5).max(0.0);
        Ok(Move {
            wheels: [left * self.max_wheel_speed, right * self.max_wheel_speed],
            reward: share * self.forward_reward + (1.0 - share) * self.rotation_reward,
            forward: share > 0.0,
            taken: Taken::Continuous([a, b]),
        })
    }
}
