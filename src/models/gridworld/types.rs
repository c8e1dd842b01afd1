//! The value types of GridWorldConfounded.

use std::fmt;

use crate::Category;

/// The robot's four moves; the discriminant times 90° is the heading in the grid frame.
#[derive(Category, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Action {
    /// Heading 0°: +x.
    #[category(label = "RIGHT")]
    Right,
    /// Heading 90°: +y.
    #[category(label = "UP")]
    Up,
    /// Heading 180°: −x.
    #[category(label = "LEFT")]
    Left,
    /// Heading 270°: −y.
    #[category(label = "DOWN")]
    Down,
}

impl Action {
    /// The heading in quarter turns (0 = +x, 1 = +y, …).
    #[inline]
    pub fn quarter_turns(self) -> i32 {
        self as i32
    }
}

/// The magnet's orientation error U.
#[derive(Category, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum OrientationError {
    /// −90°.
    #[category(label = "-90°")]
    Minus90,
    /// 0°.
    #[category(label = "0°")]
    Zero,
    /// +90°.
    #[category(label = "+90°")]
    Plus90,
}

impl OrientationError {
    /// The error in quarter turns (−1, 0, +1).
    #[inline]
    pub fn quarter_turns(self) -> i32 {
        self as i32 - 1
    }
}

/// Actuator drift: along the heading, or veering to its left or right.
#[derive(Category, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Drift {
    /// Along the heading.
    Straight,
    /// To the left of the heading (a quarter turn counter-clockwise).
    Left,
    /// To the right of the heading.
    Right,
}

impl Drift {
    /// The drift in quarter turns (0, +1, −1).
    #[inline]
    pub fn quarter_turns(self) -> i32 {
        match self {
            Drift::Straight => 0,
            Drift::Left => 1,
            Drift::Right => -1,
        }
    }
}

/// The relative transition ΔS: one cell in a compass direction.
#[derive(Category, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Shift {
    /// (+1, 0).
    #[category(label = "(+1,0)")]
    East,
    /// (0, +1).
    #[category(label = "(0,+1)")]
    North,
    /// (−1, 0).
    #[category(label = "(-1,0)")]
    West,
    /// (0, −1).
    #[category(label = "(0,-1)")]
    South,
}

impl Shift {
    /// The shift along a heading given in quarter turns (any integer).
    #[inline]
    pub fn from_quarter_turns(q: i32) -> Shift {
        // q mod 4 in 0..4 (two's complement: the low two bits, negative q included).
        Shift::ALL[(q.cast_unsigned() & 3) as usize]
    }

    /// (dx, dy).
    #[inline]
    pub fn offset(self) -> (i32, i32) {
        // A table, not a `match`: the compiler made the match a jump table, and a jump on a
        // drawn shift mispredicts (7–10% of a 5,000-particle query's samples were on it).
        const OFFSETS: [(i32, i32); 4] = [(1, 0), (0, 1), (-1, 0), (0, -1)];
        OFFSETS[self as usize]
    }
}

/// A grid position; it may lie off the grid (the robot drove off it).
#[derive(crate::SiteValue, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct Pos {
    /// Column.
    pub x: i32,
    /// Row (0 at the bottom).
    pub y: i32,
}

impl Pos {
    /// The position (x, y).
    pub const fn new(x: i32, y: i32) -> Pos {
        Pos { x, y }
    }

    /// This position moved by `d`.
    #[inline]
    pub fn shifted(self, d: Shift) -> Pos {
        let (dx, dy) = d.offset();
        Pos::new(self.x + dx, self.y + dy)
    }
}

impl fmt::Debug for Pos {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({},{})", self.x, self.y)
    }
}

impl fmt::Display for Pos {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({},{})", self.x, self.y)
    }
}

#[cfg(test)]
mod tests {
    use super::Shift;

    #[test]
    fn a_heading_of_any_integer_is_taken_mod_four() {
        for q in (-12..12).chain([i32::MIN, i32::MIN + 1, i32::MAX - 1, i32::MAX]) {
            let want = Shift::ALL[q.rem_euclid(4) as usize];
            assert_eq!(Shift::from_quarter_turns(q), want, "q = {q}");
        }
    }
}
