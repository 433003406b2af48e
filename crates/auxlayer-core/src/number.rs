//! The one way a number is written for a reader: in the terminal output of every command,
//! in figure titles, legends, labels and the cells of a report's tables, so that the
//! numbers a reader compares read alike.
//!
//! The rule: six significant digits (the leader's `x0 = 7.33861` as the paper gives it),
//! trailing zeros dropped; plain decimals for
//! `1e-3 <= |v| < 1e4`, otherwise a power of ten written as the log axes write it
//! (`9.65×10⁻⁴`, `10⁻⁵`, `-1.2×10⁵`). Zero is `0`; NaN and infinities are `NaN`, `inf`
//! and `-inf`.

/// Significant digits of every number written by [`number`].
pub const SIGNIFICANT: i32 = 6;

/// The smallest magnitude written as a plain decimal.
pub const PLAIN_FROM: f64 = 1e-3;

/// The magnitude from which a number is written as a power of ten.
pub const PLAIN_BELOW: f64 = 1e4;

/// `v` written by the rule of this module (see there).
pub fn number(v: f64) -> String {
    if v.is_nan() {
        return "NaN".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf" } else { "-inf" }.into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let (mant, e) = rounded(v);
    let a = mant.abs() * 10f64.powi(e);
    if (PLAIN_FROM..PLAIN_BELOW).contains(&a) {
        let decimals = (SIGNIFICANT - 1 - e).max(0) as usize;
        trim_zeros(format!("{:.*}", decimals, v))
    } else {
        power_of_ten(mant, e)
    }
}

/// `v` always as a power of ten, with [`number`]'s digits (`10⁻³`, `5×10⁻⁴`, `10⁰`,
/// `3×10³`): for the ticks of a log axis that reaches beyond the plain decimals, so
/// that one axis reads one way. Zero, NaN and infinities as [`number`] writes them.
pub fn scientific(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return number(v);
    }
    let (mant, e) = rounded(v);
    power_of_ten(mant, e)
}

fn power_of_ten(mant: f64, e: i32) -> String {
    let m = trim_zeros(format!("{:.*}", (SIGNIFICANT - 1) as usize, mant));
    let exp = superscript(e);
    match m.as_str() {
        "1" => format!("10{exp}"),
        "-1" => format!("-10{exp}"),
        _ => format!("{m}×10{exp}"),
    }
}

/// `v` written by [`number`] with its sign always shown (`+0.00124`, `-2×10⁻⁵`), for a
/// difference; zero is `0`.
pub fn signed(v: f64) -> String {
    let n = number(v);
    if v > 0.0 && n != "0" {
        format!("+{n}")
    } else {
        n
    }
}

/// `v = mant 10^e` with `1 <= |mant| < 10` once `mant` is rounded to the significant
/// digits (so 9.9999996e-4 is 1e-3, not 10.00000e-4).
fn rounded(v: f64) -> (f64, i32) {
    let mut e = v.abs().log10().floor() as i32;
    let scale = 10f64.powi(SIGNIFICANT - 1);
    let mut mant = (v / 10f64.powi(e) * scale).round() / scale;
    if mant.abs() >= 10.0 {
        mant /= 10.0;
        e += 1;
    } else if mant.abs() < 1.0 {
        // log10 of a power of ten can fall a hair short.
        mant *= 10.0;
        e -= 1;
    }
    (mant, e)
}

fn superscript(e: i32) -> String {
    const SUP: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::new();
    if e < 0 {
        s.push('⁻');
    }
    for d in e.unsigned_abs().to_string().bytes() {
        s.push(SUP[usize::from(d - b'0')]);
    }
    s
}

fn trim_zeros(s: String) -> String {
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// A text with every power of ten written by [`number`] turned into the `e` notation a
/// program reads (`9.65×10⁻⁴` becomes `9.65e-4`, `10⁻⁵` becomes `1e-5`): for CSV files,
/// whose cells are the same as a table's shown to a reader.
pub fn ascii_exponents(text: &str) -> String {
    let sup = |c: char| -> Option<char> {
        match c {
            '⁰' => Some('0'),
            '¹' => Some('1'),
            '²' => Some('2'),
            '³' => Some('3'),
            '⁴'..='⁹' => char::from_digit(c as u32 - '⁴' as u32 + 4, 10),
            '⁻' => Some('-'),
            _ => None,
        }
    };
    let chars: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < chars.len() {
        // "10" followed by a superscript exponent.
        if chars[i] == '1'
            && chars.get(i + 1) == Some(&'0')
            && chars.get(i + 2).and_then(|c| sup(*c)).is_some()
        {
            let mut j = i + 2;
            let mut exp = String::new();
            while let Some(d) = chars.get(j).and_then(|c| sup(*c)) {
                exp.push(d);
                j += 1;
            }
            if out.ends_with('×') {
                out.pop();
            } else {
                // `10ᵏ` alone: a mantissa of one, unless a digit is glued before it.
                let glued = out.chars().last().is_some_and(|c| c.is_ascii_digit());
                if !glued {
                    out.push('1');
                }
            }
            out.push('e');
            out.push_str(&exp);
            i = j;
            continue;
        }
        out.push(chars[i]);
        i += 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn six_significant_digits_plain_in_the_middle_range() {
        assert_eq!(number(0.0193), "0.0193");
        assert_eq!(number(9.65e-3), "0.00965");
        assert_eq!(number(0.012_43), "0.01243");
        assert_eq!(number(4.629_354e-3), "0.00462935");
        assert_eq!(number(103.810_021_2), "103.81");
        assert_eq!(number(7.338_61), "7.33861");
        assert_eq!(number(5.783_185_307), "5.78319");
        assert_eq!(number(2.5), "2.5");
        assert_eq!(number(-5.0), "-5");
        assert_eq!(number(1e-3), "0.001");
        assert_eq!(number(9999.4), "9999.4");
        assert_eq!(number(0.0), "0");
        assert_eq!(number(-0.0), "0");
        assert_eq!(number(-0.000_01), "-10⁻⁵");
    }

    #[test]
    fn scientific_is_always_a_power_of_ten() {
        assert_eq!(scientific(0.001), "10⁻³");
        assert_eq!(scientific(5e-4), "5×10⁻⁴");
        assert_eq!(scientific(1.0), "10⁰");
        assert_eq!(scientific(3000.0), "3×10³");
        assert_eq!(scientific(-0.02), "-2×10⁻²");
        assert_eq!(scientific(0.0), "0");
        assert_eq!(scientific(f64::INFINITY), "inf");
    }

    #[test]
    fn a_difference_shows_its_sign() {
        assert_eq!(signed(2.4e-5), "+2.4×10⁻⁵");
        assert_eq!(signed(-0.001_24), "-0.00124");
        assert_eq!(signed(0.0), "0");
        assert_eq!(signed(-0.0), "0");
        assert_eq!(signed(f64::NAN), "NaN");
    }

    #[test]
    fn powers_of_ten_outside_it_and_at_the_rounded_edges() {
        assert_eq!(number(9.65e-4), "9.65×10⁻⁴");
        assert_eq!(number(1e-5), "10⁻⁵");
        assert_eq!(number(1.234_567_8e-9), "1.23457×10⁻⁹");
        assert_eq!(number(12_345.0), "1.2345×10⁴");
        assert_eq!(number(-2e6), "-2×10⁶");
        // Rounding to six digits crosses a boundary of the range.
        assert_eq!(number(9_999.999_6), "10⁴");
        assert_eq!(number(9.999_999_6e-4), "0.001");
        assert_eq!(number(f64::NAN), "NaN");
        assert_eq!(number(f64::NEG_INFINITY), "-inf");
    }

    #[test]
    fn the_e_notation_of_a_text_reads_back_as_the_same_numbers() {
        for v in [9.65e-4, 1e-5, -1.2e5, 1.234_56e-9, 0.012_43, 123.0, -2e-12] {
            let ascii = ascii_exponents(&number(v));
            let back: f64 = ascii.parse().unwrap();
            assert!(
                (back - v).abs() <= 5e-6 * v.abs(),
                "{v}: {ascii} reads {back}"
            );
        }
        assert_eq!(
            ascii_exponents("0.0124 / 9.65×10⁻⁴ s, 10⁻⁵ and 2x10"),
            "0.0124 / 9.65e-4 s, 1e-5 and 2x10"
        );
    }
}
