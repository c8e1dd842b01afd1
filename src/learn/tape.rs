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
//! let g = tape::gradient(f).unwrap();
//! assert!((g.wrt(x) - (3.0 + 0.5)).abs() < 1e-12);
//! assert!((g.wrt(y) - 2.0).abs() < 1e-12);
//! ```

use std::cell::RefCell;
use std::fmt;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};
use std::sync::atomic::{AtomicU32, Ordering};

use crate::real::{Real, digamma, ln_gamma, normal_cdf};
use crate::value::{SiteValue, Value};

const NONE: u32 = u32::MAX;

/// The tape id of a [`Var`] that mixed tapes (or outgrew one): every result computed from it
/// carries it, and [`gradient`] refuses it.
const POISON: u32 = u32::MAX;

/// The most nodes one tape holds (indices are `u32`, and `u32::MAX` means "no parent"); a
/// node past it makes every `Var` computed from it refused by [`gradient`].
pub const MAX_NODES: usize = (u32::MAX - 1) as usize;

#[derive(Clone, Copy)]
struct Node {
    a: u32,
    b: u32,
    da: f64,
    db: f64,
}

struct Tape {
    /// This tape's id: unique across threads and renewed by [`reset`] (0: none taken yet).
    id: u32,
    nodes: Vec<Node>,
}

impl Tape {
    fn id(&mut self) -> u32 {
        if self.id == 0 {
            self.id = fresh_id();
        }
        self.id
    }
}

/// A tape id no other tape has had (ids wrap after 2³² − 2 resets; 0 and [`POISON`] are never
/// handed out).
fn fresh_id() -> u32 {
    static NEXT: AtomicU32 = AtomicU32::new(1);
    loop {
        let id = NEXT.fetch_add(1, Ordering::Relaxed);
        if id != 0 && id != POISON {
            return id;
        }
    }
}

thread_local! {
    static TAPE: RefCell<Tape> = const { RefCell::new(Tape { id: 0, nodes: Vec::new() }) };
}

/// A [`Var`] that [`gradient`] cannot differentiate here.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum TapeError {
    /// The output was recorded on another thread's tape, before the last [`reset`], or mixes
    /// `Var`s of two tapes.
    #[error(
        "this Var was not recorded on this thread's current tape (it was built on another \
         thread, before the last `tape::reset()`, or from Vars of two tapes): build the \
         function and take its gradient on one thread, after the last reset"
    )]
    OtherTape,
    /// The tape outgrew [`MAX_NODES`].
    #[error(
        "the tape outgrew its {} nodes: take gradients of smaller pieces (fewer records per \
         step) and add them",
        MAX_NODES
    )]
    Full,
}

impl From<TapeError> for crate::Error {
    fn from(e: TapeError) -> Self {
        crate::Error::InvalidQuery(e.to_string())
    }
}

/// Clears this thread's tape (keeping its memory) and gives it a new id: `Var`s recorded
/// before are refused by [`gradient`] from then on. Call it before building a new function.
pub fn reset() {
    TAPE.with(|t| {
        let mut t = t.borrow_mut();
        t.nodes.clear();
        t.id = fresh_id();
    });
}

/// The number of nodes on this thread's tape.
pub fn len() -> usize {
    TAPE.with(|t| t.borrow().nodes.len())
}

/// Records a node whose parents belong to tape `tape` (any tape for a leaf): its index and
/// the tape's id, or [`POISON`] when `tape` is not this thread's current tape or it is full.
#[inline]
fn push(tape: Option<u32>, a: u32, da: f64, b: u32, db: f64) -> (u32, u32) {
    TAPE.with(|t| {
        let mut t = t.borrow_mut();
        let id = t.id();
        let n = t.nodes.len();
        if tape.is_some_and(|p| p != id) || n >= MAX_NODES {
            return (0, POISON);
        }
        t.nodes.push(Node { a, b, da, db });
        (crate::cast::id32(n), id)
    })
}

/// A real number that records how it was computed, for reverse-mode gradients.
#[derive(Clone, Copy)]
pub struct Var {
    val: f64,
    idx: u32,
    /// The id of the tape `idx` indexes (unused by a constant).
    tape: u32,
}

impl Var {
    /// A constant: no gradient flows into it.
    #[inline]
    pub fn constant(val: f64) -> Var {
        Var {
            val,
            idx: NONE,
            tape: 0,
        }
    }

    /// A new input (a leaf of this thread's tape) with value `val`.
    pub fn input(val: f64) -> Var {
        let (idx, tape) = push(None, NONE, 0.0, NONE, 0.0);
        Var { val, idx, tape }
    }

    #[inline]
    fn node(val: f64, tape: u32, a: u32, da: f64, b: u32, db: f64) -> Var {
        let (idx, tape) = push(Some(tape), a, da, b, db);
        Var { val, idx, tape }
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
        Var::node(val, self.tape, self.idx, d, NONE, 0.0)
    }

    #[inline]
    fn binary(self, other: Var, val: f64, da: f64, db: f64) -> Var {
        match (self.idx, other.idx) {
            (NONE, NONE) => Var::constant(val),
            (a, NONE) => Var::node(val, self.tape, a, da, NONE, 0.0),
            (NONE, b) => Var::node(val, other.tape, b, db, NONE, 0.0),
            // Two tapes mixed: the result is poisoned (its parents' ids differ).
            (a, b) if self.tape != other.tape => Var::node(val, POISON, a, da, b, db),
            (a, b) => Var::node(val, self.tape, a, da, b, db),
        }
    }
}

/// The gradient of one output with respect to every node of the tape.
pub struct Gradient {
    adjoint: Vec<f64>,
    tape: u32,
}

impl Gradient {
    /// ∂output/∂x: 0 for a constant, for a variable the output does not depend on, and for a
    /// `Var` of another tape (which the output cannot depend on).
    pub fn wrt(&self, x: Var) -> f64 {
        if x.idx == NONE || x.tape != self.tape {
            0.0
        } else {
            self.adjoint.get(x.idx as usize).copied().unwrap_or(0.0)
        }
    }
}

/// Sweeps this thread's tape backwards from `output`: one pass for every input at once.
///
/// # Errors
/// [`TapeError::OtherTape`] when `output` was recorded on another thread, before the last
/// [`reset`], or from `Var`s of two tapes; [`TapeError::Full`] when the tape outgrew
/// [`MAX_NODES`].
///
/// ```
/// use cardespot::learn::tape::{self, TapeError, Var};
///
/// tape::reset();
/// let x = Var::input(2.0);
/// let y = std::thread::spawn(move || x * x).join().unwrap();
/// assert_eq!(tape::gradient(y).err(), Some(TapeError::OtherTape));
/// ```
pub fn gradient(output: Var) -> Result<Gradient, TapeError> {
    let mut adjoint = Vec::new();
    gradient_into(output, &mut adjoint)?;
    Ok(Gradient {
        adjoint,
        tape: output.tape,
    })
}

/// [`gradient`] into a reused buffer (read it with [`adjoint_of`]).
///
/// # Errors
/// As [`gradient`].
pub fn gradient_into(output: Var, adjoint: &mut Vec<f64>) -> Result<(), TapeError> {
    adjoint.clear();
    if output.idx == NONE {
        return Ok(());
    }
    TAPE.with(|t| {
        let t = t.borrow();
        if output.tape == POISON {
            return Err(if t.nodes.len() >= MAX_NODES {
                TapeError::Full
            } else {
                TapeError::OtherTape
            });
        }
        if output.tape != t.id {
            return Err(TapeError::OtherTape);
        }
        let t = &t.nodes;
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
        Ok(())
    })
}

/// The adjoint of `x` in a buffer that [`gradient_into`] filled on this thread's current tape:
/// 0 for a constant and for a `Var` of another tape (another thread, before the last
/// [`reset`], or poisoned), on which an output of the current tape cannot depend.
pub fn adjoint_of(adjoint: &[f64], x: Var) -> f64 {
    if x.idx == NONE || x.tape == POISON || TAPE.with(|t| t.borrow().id) != x.tape {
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
    fn normal_cdf(self) -> Self {
        // dΦ/dx = φ(x) = e^{−x²/2} / √(2π).
        let density = (-0.5 * self.val * self.val).exp() / (2.0 * std::f64::consts::PI).sqrt();
        self.unary(normal_cdf(self.val), density)
    }
}
