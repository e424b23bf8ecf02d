//! Polynomials with ascending coefficients in fixed-size arrays, and their real roots.

// ---------------------------------------------------------------------------------------
// Polynomials (ascending coefficients, fixed size)
// ---------------------------------------------------------------------------------------

/// The product `a·b`: `C = A + B − 1` coefficients (checked at compile time).
#[inline]
pub(crate) fn mul<const A: usize, const B: usize, const C: usize>(
    a: &[f64; A],
    b: &[f64; B],
) -> [f64; C] {
    const { assert!(C + 1 == A + B, "a product has A + B − 1 coefficients") };
    let mut c = [0.0; C];
    for i in 0..A {
        for j in 0..B {
            c[i + j] += a[i] * b[j];
        }
    }
    c
}

#[inline]
pub(crate) fn sub5(a: &[f64; 5], b: &[f64; 5]) -> [f64; 5] {
    std::array::from_fn(|k| a[k] - b[k])
}

/// `Σ c_k x^k` by Horner.
#[inline]
pub(crate) fn horner(c: &[f64], x: f64) -> f64 {
    let mut v = 0.0;
    for &a in c.iter().rev() {
        v = v * x + a;
    }
    v
}

/// `Σ |c_k| |x|^k`: the size of the terms whose sum [`horner`] returns.
#[inline]
pub(crate) fn magnitude(c: &[f64], x: f64) -> f64 {
    let ax = x.abs();
    let mut v = 0.0;
    for &a in c.iter().rev() {
        v = v * ax + a.abs();
    }
    v
}

pub(crate) const MAX_DEGREE: usize = 8;

/// `(p(x), p'(x))` in one Horner pass.
#[inline]
pub(crate) fn horner2(c: &[f64], x: f64) -> (f64, f64) {
    let mut v = 0.0;
    let mut d = 0.0;
    for &a in c.iter().rev() {
        d = d * x + v;
        v = v * x + a;
    }
    (v, d)
}

/// The root of `p` in the bracket `[a, b]` where `p` is monotone and changes sign
/// (`fa = p(a)`, `fb = p(b)`): Newton safeguarded by bisection, to the relative step `rel`.
pub(crate) fn bracketed_root(p: &[f64], a: f64, b: f64, fa: f64, fb: f64, rel: f64) -> f64 {
    let (mut lo, mut hi) = if fa < 0.0 { (a, b) } else { (b, a) };
    // Regula falsi start.
    let mut x = a - fa * (b - a) / (fb - fa);
    if !(x > a.min(b) && x < a.max(b)) {
        x = 0.5 * (a + b);
    }
    // Numerical Recipes' rtsafe: Newton while it stays in the bracket and halves the step
    // every two iterations, else bisection.
    let mut dx_old = (b - a).abs();
    let mut dx = dx_old;
    for _ in 0..200 {
        let (f, df) = horner2(p, x);
        if f == 0.0 {
            return x;
        }
        if f < 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let newton_ok = df != 0.0
            && ((x - hi) * df - f) * ((x - lo) * df - f) < 0.0
            && (2.0 * f).abs() <= (dx_old * df).abs();
        dx_old = dx;
        if newton_ok {
            dx = f / df;
            x -= dx;
        } else {
            dx = 0.5 * (hi - lo);
            x = lo + dx;
        }
        if dx.abs() <= rel * x.abs().max(1e-3) {
            break;
        }
    }
    x
}

/// Real roots of `c` (ascending, degree `n = c.len() − 1` in `1..=8`, leading coefficient
/// non-zero) in the open interval `(lo, hi)`, ascending, followed by the critical points
/// where the polynomial nearly touches zero (`|p| ≤ 1e-9·Σ|c_k x^k|`, a blurred double root).
/// Returns `(roots, count)`.
pub(crate) fn real_roots(c: &[f64], lo: f64, hi: f64) -> ([f64; 2 * MAX_DEGREE], usize) {
    let n = c.len() - 1;
    let mut out = [0.0; 2 * MAX_DEGREE];
    let mut count = 0;
    if n == 0 {
        return (out, 0);
    }
    // ders[k] = k-th derivative, degree n − k.
    let mut ders = [[0.0; MAX_DEGREE + 1]; MAX_DEGREE];
    ders[0][..=n].copy_from_slice(c);
    for k in 1..n {
        for j in 0..=(n - k) {
            ders[k][j] = ders[k - 1][j + 1] * (j + 1) as f64;
        }
    }
    let mut crit = [0.0; MAX_DEGREE];
    let mut nc = 0;
    {
        let a = &ders[n - 1];
        let r = -a[0] / a[1];
        if r > lo && r < hi {
            crit[0] = r;
            nc = 1;
        }
        if n == 1 {
            out[0] = crit[0];
            return (out, nc);
        }
    }
    for k in (0..n - 1).rev() {
        let p = &ders[k][..=n - k];
        // The polynomial's and its derivative's roots to round-off; higher ones (which only bracket) to 1e-9.
        let rel = if k <= 1 { 4.0 * f64::EPSILON } else { 1e-9 };
        let mut new = [0.0; MAX_DEGREE];
        let mut nn = 0;
        let mut touch = [0.0; MAX_DEGREE];
        let mut nt = 0;
        let (mut a, mut fa) = (lo, horner(p, lo));
        for idx in 0..=nc {
            let b = if idx < nc { crit[idx] } else { hi };
            let fb = horner(p, b);
            if fb == 0.0 {
                if b < hi {
                    new[nn] = b;
                    nn += 1;
                }
            } else if fa != 0.0 && (fa < 0.0) != (fb < 0.0) {
                new[nn] = bracketed_root(p, a, b, fa, fb, rel);
                nn += 1;
            } else if k == 0 && idx < nc && fb.abs() <= 1e-9 * magnitude(p, b) {
                touch[nt] = b;
                nt += 1;
            }
            a = b;
            fa = fb;
        }
        if k == 0 {
            out[..nn].copy_from_slice(&new[..nn]);
            out[nn..nn + nt].copy_from_slice(&touch[..nt]);
            count = nn + nt;
        }
        crit = new;
        nc = nn;
    }
    (out, count)
}

/// The coefficients with near-zero leading ones removed (relative 1e-12): `(c, degree)`.
pub(crate) fn trimmed(c: &[f64; 7]) -> ([f64; 7], usize) {
    let big = c.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut n = 6;
    while n > 0 && c[n].abs() <= 1e-12 * big {
        n -= 1;
    }
    (*c, n)
}

/// Cauchy's bound: every root has `|t| < 1 + max |c_k / c_n|`.
pub(crate) fn cauchy_bound(c: &[f64]) -> f64 {
    let n = c.len() - 1;
    let lead = c[n].abs();
    1.0 + c[..n].iter().fold(0.0f64, |m, v| m.max(v.abs() / lead))
}
