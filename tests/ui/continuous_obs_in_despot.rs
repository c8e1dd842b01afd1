// A tree planner branches on equal observations: a continuous one is refused at compile time (use planner::Pomcpow).
use cardespot::planner::{Budget, Despot, DespotConfig, TrivialLowerBound, TrivialUpperBound};
use cardespot::pomdp::{Continuous, Pomdp, Step, ValuedAction};
use cardespot::rng::Stream;

struct Room;

impl Pomdp for Room {
    type State = f64;
    type Obs = Continuous<f64>;
    fn num_actions(&self) -> usize {
        1
    }
    fn discount(&self) -> f64 {
        0.9
    }
    fn step(&self, x: &f64, _a: usize, _rng: &mut Stream) -> cardespot::Result<Step<f64, Continuous<f64>>> {
        Ok(Step { next: *x, reward: 0.0, obs: Continuous(*x), terminal: false })
    }
    fn initial_belief(&self) -> Vec<(f64, f64)> {
        vec![(0.0, 1.0)]
    }
    fn max_reward(&self) -> f64 {
        0.0
    }
    fn best_worst_action(&self) -> ValuedAction {
        ValuedAction { action: 0, value: 0.0 }
    }
}

fn main() {
    let config = DespotConfig::default().budget(Budget::Trials(10));
    let _ = Despot::for_model(&Room, config, TrivialLowerBound, TrivialUpperBound);
}
