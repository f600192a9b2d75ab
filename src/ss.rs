//! State space: single-input single-output blocks, and the builder that wires
//! blocks into one autonomous linear system `z' = M z`, signals `= S z`.

use crate::error::{Error, ErrorKind, Result};
use nalgebra::{DMatrix, DVector};

/// A SISO block x' = A x + B u, y = C x + D u (python-control's `ss`).
#[derive(Clone, Debug, PartialEq)]
pub struct Ss {
    pub a: DMatrix<f64>,
    pub b: DVector<f64>,
    pub c: DVector<f64>,
    pub d: f64,
}

impl Ss {
    pub fn zeros(n: usize) -> Ss {
        Ss {
            a: DMatrix::zeros(n, n),
            b: DVector::zeros(n),
            c: DVector::zeros(n),
            d: 0.0,
        }
    }
    pub fn order(&self) -> usize {
        self.a.nrows()
    }

    /// The same block after a diagonal similarity by powers of two that balances
    /// A (exact in floating point): companion forms of spread poles have entries
    /// of very different sizes, which the matrix exponential then loses digits to.
    pub fn balanced(&self) -> Ss {
        let mut a = self.a.clone();
        let d = crate::roots::balance(&mut a);
        let b = DVector::from_iterator(d.len(), self.b.iter().zip(&d).map(|(b, di)| b / di));
        let c = DVector::from_iterator(d.len(), self.c.iter().zip(&d).map(|(c, di)| c * di));
        Ss { a, b, c, d: self.d }
    }
}

/// A signal of the diagram, by index into the builder's signal list.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Sig(pub usize);

/// How a signal is defined: a block's output, or a weighted sum of signals.
#[derive(Clone, Debug)]
enum Def {
    /// Output of block `b`: `C x_b + D (its input)`.
    Block(usize),
    Sum(Vec<(f64, Sig)>),
    /// Defined later with [`Diagram::define`] (for loops written in any order).
    Pending,
}

#[derive(Clone, Debug)]
struct Block {
    ss: Ss,
    /// The block's input, a weighted sum of signals.
    input: Vec<(f64, Sig)>,
    /// First state index.
    offset: usize,
    /// Initial state.
    x0: DVector<f64>,
}

/// Blocks and sums; [`Diagram::compile`] solves the algebraic part and returns
/// the interconnection as one autonomous system.
#[derive(Clone, Debug, Default)]
pub struct Diagram {
    blocks: Vec<Block>,
    sigs: Vec<Def>,
    states: usize,
}

/// `z' = m z`; every signal is `s z` (row per signal).
#[derive(Clone, Debug)]
pub struct Lti {
    pub m: DMatrix<f64>,
    pub s: DMatrix<f64>,
    pub z0: DVector<f64>,
}

impl Diagram {
    pub fn new() -> Diagram {
        Diagram::default()
    }
    pub fn states(&self) -> usize {
        self.states
    }
    /// Adds a block driven by `input`; returns its output signal and its first state index.
    pub fn block(&mut self, ss: Ss, x0: DVector<f64>, input: Vec<(f64, Sig)>) -> (Sig, usize) {
        let offset = self.states;
        self.states += ss.order();
        self.blocks.push(Block {
            ss,
            input,
            offset,
            x0,
        });
        self.sigs.push(Def::Block(self.blocks.len() - 1));
        (Sig(self.sigs.len() - 1), offset)
    }
    pub fn sum(&mut self, terms: Vec<(f64, Sig)>) -> Sig {
        self.sigs.push(Def::Sum(terms));
        Sig(self.sigs.len() - 1)
    }
    /// A signal to be defined later, so a block can take an input that is computed downstream of it.
    pub fn pending(&mut self) -> Sig {
        self.sigs.push(Def::Pending);
        Sig(self.sigs.len() - 1)
    }
    pub fn define(&mut self, sig: Sig, terms: Vec<(f64, Sig)>) {
        self.sigs[sig.0] = Def::Sum(terms);
    }
    /// Solves `sig = P z + N sig` for every signal and assembles `z' = M z`.
    /// Without an algebraic loop the rows come by substitution in dependency
    /// order, so terms that cancel (model minus plant) cancel exactly; with one,
    /// by LU, and a singular `I - N` is an ill-posed loop: an error.
    pub fn compile(&self) -> Result<Lti> {
        let s = match self.substitute() {
            Some(s) => s,
            None => self.solve_loop()?,
        };
        let n = self.states;
        let mut m = DMatrix::<f64>::zeros(n, n);
        let mut z0 = DVector::<f64>::zeros(n);
        for blk in &self.blocks {
            let o = blk.offset;
            let k = blk.ss.order();
            m.view_mut((o, o), (k, k)).copy_from(&blk.ss.a);
            z0.rows_mut(o, k).copy_from(&blk.x0);
            for &(g, Sig(j)) in &blk.input {
                for i in 0..k {
                    let bi = blk.ss.b[i] * g;
                    if bi != 0.0 {
                        for c in 0..n {
                            m[(o + i, c)] += bi * s[(j, c)];
                        }
                    }
                }
            }
        }
        Ok(Lti { m, s, z0 })
    }

    /// What feeds signal k directly (not through a state).
    fn direct(&self, k: usize) -> Vec<(f64, Sig)> {
        match &self.sigs[k] {
            Def::Block(b) => {
                let blk = &self.blocks[*b];
                if blk.ss.d == 0.0 {
                    Vec::new()
                } else {
                    blk.input.iter().map(|&(g, j)| (blk.ss.d * g, j)).collect()
                }
            }
            Def::Sum(t) => t.clone(),
            Def::Pending => Vec::new(),
        }
    }

    fn state_part(&self, k: usize) -> DVector<f64> {
        let mut row = DVector::zeros(self.states);
        if let Def::Block(b) = &self.sigs[k] {
            let blk = &self.blocks[*b];
            for i in 0..blk.ss.order() {
                row[blk.offset + i] = blk.ss.c[i];
            }
        }
        row
    }

    /// Rows by depth-first substitution; `None` when the direct paths form a loop.
    fn substitute(&self) -> Option<DMatrix<f64>> {
        let ns = self.sigs.len();
        // 0 = not started, 1 = on the stack, 2 = done
        let mut mark = vec![0u8; ns];
        let mut rows: Vec<Option<DVector<f64>>> = vec![None; ns];
        let mut order = Vec::with_capacity(ns);
        for root in 0..ns {
            let mut stack = vec![(root, false)];
            while let Some((k, expanded)) = stack.pop() {
                if expanded {
                    mark[k] = 2;
                    order.push(k);
                    continue;
                }
                match mark[k] {
                    2 => continue,
                    1 => return None,
                    _ => {}
                }
                mark[k] = 1;
                stack.push((k, true));
                for (_, Sig(j)) in self.direct(k) {
                    match mark[j] {
                        1 => return None,
                        0 => stack.push((j, false)),
                        _ => {}
                    }
                }
            }
        }
        for &k in &order {
            let mut row = self.state_part(k);
            for (g, Sig(j)) in self.direct(k) {
                row.axpy(g, rows[j].as_ref()?, 1.0);
            }
            rows[k] = Some(row);
        }
        let mut s = DMatrix::zeros(ns, self.states);
        for (k, r) in rows.into_iter().enumerate() {
            s.row_mut(k).copy_from(&r?.transpose());
        }
        Some(s)
    }

    fn solve_loop(&self) -> Result<DMatrix<f64>> {
        let ns = self.sigs.len();
        let mut p = DMatrix::<f64>::zeros(ns, self.states);
        let mut iminus = DMatrix::<f64>::identity(ns, ns);
        for k in 0..ns {
            p.row_mut(k).copy_from(&self.state_part(k).transpose());
            for (g, Sig(j)) in self.direct(k) {
                iminus[(k, j)] -= g;
            }
        }
        let lu = iminus.lu();
        let det = lu.determinant();
        match lu.solve(&p) {
            Some(s) if det.abs() > 1e-12 && s.iter().all(|v| v.is_finite()) => Ok(s),
            _ => Err(Error::new(
                ErrorKind::Design,
                "the loop through the direct feedthroughs (D terms) is ill-posed: 1 minus its gain is zero, so \
                 the signals are not defined; make q or the plant strictly proper, or the model closer to the plant",
            )),
        }
    }
}
