//! A small reverse-mode automatic differentiation tape and its scalar [`Var`].
//!
//! Every arithmetic operation on [`Var`]s records one node (its parents and the local partial
//! derivatives) on a thread-local tape; [`gradient`] sweeps the tape backwards once, so the
//! cost of a gradient is a small multiple of the cost of the function, whatever the number of
//! inputs. Constants (`Var::constant`, or any `f64` mixed in) record nothing.
//!
//! ```
//! use cardespot::learn::tape::{self, Var};
//! use cardespot::real::Real;
//!
//! tape::reset();
//! let x = Var::input(2.0);
//! let y = Var::input(3.0);
//! let f = x * y + x.ln();
//! let g = tape::gradient(f);
//! assert!((g.wrt(x) - (3.0 + 0.5)).abs() < 1e-12);
//! assert!((g.wrt(y) - 2.0).abs() < 1e-12);
//! ```

use std::cell::RefCell;
use std::fmt;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

use crate::real::{Real, digamma, ln_gamma};
use crate::value::{SiteValue, Value};

const NONE: u32 = u32::MAX;

#[derive(Clone, Copy)]
struct Node {
    a: u32,
    b: u32,
    da: f64,
    db: f64,
}

thread_local! {
    static TAPE: RefCell<Vec<Node>> = const { RefCell::new(Vec::new()) };
}

/// Clears this thread's tape (keeping its memory). Call it before building a new function.
pub fn reset() {
    TAPE.with(|t| t.borrow_mut().clear());
}

/// The number of nodes on this thread's tape.
pub fn len() -> usize {
    TAPE.with(|t| t.borrow().len())
}

#[inline]
fn push(a: u32, da: f64, b: u32, db: f64) -> u32 {
    TAPE.with(|t| {
        let mut t = t.borrow_mut();
        let i = crate::cast::id32(t.len());
        t.push(Node { a, b, da, db });
        i
    })
}

/// A real number that records how it was computed, for reverse-mode gradients.
#[derive(Clone, Copy)]
pub struct Var {
    val: f64,
    idx: u32,
}

impl Var {
    /// A constant: no gradient flows into it.
    #[inline]
    pub fn constant(val: f64) -> Var {
        Var { val, idx: NONE }
    }

    /// A new input (a leaf of the tape) with value `val`.
    pub fn input(val: f64) -> Var {
        Var {
            val,
            idx: push(NONE, 0.0, NONE, 0.0),
        }
    }

    /// The value.
    #[inline]
    pub fn value(self) -> f64 {
        self.val
    }

    #[inline]
    fn unary(self, val: f64, d: f64) -> Var {
        if self.idx == NONE {
            return Var::constant(val);
        }
        Var {
            val,
            idx: push(self.idx, d, NONE, 0.0),
        }
    }

    #[inline]
    fn binary(self, other: Var, val: f64, da: f64, db: f64) -> Var {
        match (self.idx, other.idx) {
            (NONE, NONE) => Var::constant(val),
            (a, NONE) => Var {
                val,
                idx: push(a, da, NONE, 0.0),
            },
            (NONE, b) => Var {
                val,
                idx: push(b, db, NONE, 0.0),
            },
            (a, b) => Var {
                val,
                idx: push(a, da, b, db),
            },
        }
    }
}

/// The gradient of one output with respect to every node of the tape.
pub struct Gradient {
    adjoint: Vec<f64>,
}

impl Gradient {
    /// ∂output/∂x (0 for a constant or a variable the output does not depend on).
    pub fn wrt(&self, x: Var) -> f64 {
        if x.idx == NONE {
            0.0
        } else {
            self.adjoint.get(x.idx as usize).copied().unwrap_or(0.0)
        }
    }
}

/// Sweeps the tape backwards from `output`: one pass for every input at once.
pub fn gradient(output: Var) -> Gradient {
    let mut adjoint = Vec::new();
    gradient_into(output, &mut adjoint);
    Gradient { adjoint }
}

/// [`gradient`] into a reused buffer.
pub fn gradient_into(output: Var, adjoint: &mut Vec<f64>) {
    adjoint.clear();
    if output.idx == NONE {
        return;
    }
    TAPE.with(|t| {
        let t = t.borrow();
        let n = output.idx as usize + 1;
        adjoint.resize(n, 0.0);
        adjoint[n - 1] = 1.0;
        for i in (0..n).rev() {
            let g = adjoint[i];
            if g == 0.0 {
                continue;
            }
            let node = t[i];
            if node.a != NONE {
                adjoint[node.a as usize] += g * node.da;
            }
            if node.b != NONE {
                adjoint[node.b as usize] += g * node.db;
            }
        }
    });
}

/// The adjoint of `x` in a buffer filled by [`gradient_into`].
pub fn adjoint_of(adjoint: &[f64], x: Var) -> f64 {
    if x.idx == NONE {
        0.0
    } else {
        adjoint.get(x.idx as usize).copied().unwrap_or(0.0)
    }
}

impl fmt::Debug for Var {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Var({})", self.val)
    }
}

impl fmt::Display for Var {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.val, f)
    }
}

impl PartialEq for Var {
    fn eq(&self, other: &Self) -> bool {
        self.val == other.val
    }
}

impl PartialOrd for Var {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        self.val.partial_cmp(&other.val)
    }
}

impl Add for Var {
    type Output = Var;
    #[inline]
    fn add(self, o: Var) -> Var {
        self.binary(o, self.val + o.val, 1.0, 1.0)
    }
}
impl Sub for Var {
    type Output = Var;
    #[inline]
    fn sub(self, o: Var) -> Var {
        self.binary(o, self.val - o.val, 1.0, -1.0)
    }
}
impl Mul for Var {
    type Output = Var;
    #[inline]
    fn mul(self, o: Var) -> Var {
        self.binary(o, self.val * o.val, o.val, self.val)
    }
}
impl Div for Var {
    type Output = Var;
    #[inline]
    fn div(self, o: Var) -> Var {
        let q = self.val / o.val;
        self.binary(o, q, 1.0 / o.val, -q / o.val)
    }
}
impl Neg for Var {
    type Output = Var;
    #[inline]
    fn neg(self) -> Var {
        self.unary(-self.val, -1.0)
    }
}
impl Add<f64> for Var {
    type Output = Var;
    #[inline]
    fn add(self, o: f64) -> Var {
        self.unary(self.val + o, 1.0)
    }
}
impl Sub<f64> for Var {
    type Output = Var;
    #[inline]
    fn sub(self, o: f64) -> Var {
        self.unary(self.val - o, 1.0)
    }
}
impl Mul<f64> for Var {
    type Output = Var;
    #[inline]
    fn mul(self, o: f64) -> Var {
        self.unary(self.val * o, o)
    }
}
impl Div<f64> for Var {
    type Output = Var;
    #[inline]
    fn div(self, o: f64) -> Var {
        self.unary(self.val / o, 1.0 / o)
    }
}
impl AddAssign for Var {
    fn add_assign(&mut self, o: Var) {
        *self = *self + o;
    }
}
impl SubAssign for Var {
    fn sub_assign(&mut self, o: Var) {
        *self = *self - o;
    }
}
impl MulAssign for Var {
    fn mul_assign(&mut self, o: Var) {
        *self = *self * o;
    }
}

impl SiteValue for Var {
    const TYPE_NAME: &'static str = "f64";
    fn to_value(&self) -> Value {
        Value::Real(self.val)
    }
    fn from_value(value: &Value) -> Option<Self> {
        f64::from_value(value).map(Var::constant)
    }
}

impl Real for Var {
    #[inline]
    fn from_f64(x: f64) -> Self {
        Var::constant(x)
    }
    #[inline]
    fn to_f64(self) -> f64 {
        self.val
    }
    fn exp(self) -> Self {
        let e = self.val.exp();
        self.unary(e, e)
    }
    fn ln(self) -> Self {
        self.unary(self.val.ln(), 1.0 / self.val)
    }
    fn ln_1p(self) -> Self {
        self.unary(self.val.ln_1p(), 1.0 / (1.0 + self.val))
    }
    fn sqrt(self) -> Self {
        let r = self.val.sqrt();
        self.unary(r, 0.5 / r)
    }
    fn powi(self, n: i32) -> Self {
        let d = if n == 0 {
            0.0
        } else {
            n as f64 * self.val.powi(n - 1)
        };
        self.unary(self.val.powi(n), d)
    }
    fn ln_gamma(self) -> Self {
        self.unary(ln_gamma(self.val), digamma(self.val))
    }
}
