//! Property tests of the expression front end: any text parses or fails
//! cleanly, and a parsed gait evaluates to numbers or non-finite values
//! (never a panic) at any time; the length and nesting caps bound the work.

use proptest::prelude::*;
use snakephase::expr::{Expr, TimeExpr};

/// Expressions from the gait grammar: numbers (also in scientific
/// notation), `t`, `pi`, unary minus, binary operators and functions.
fn grammar() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        Just("t".to_string()),
        Just("pi".to_string()),
        (-1e6f64..1e6).prop_map(|v| format!("{v}")),
        (-400i32..400).prop_map(|e| format!("1.5e{e}")),
    ];
    leaf.prop_recursive(8, 64, 3, |inner| {
        prop_oneof![
            (
                inner.clone(),
                inner.clone(),
                prop::sample::select(vec!["+", "-", "*", "/", "^"])
            )
                .prop_map(|(a, b, op)| format!("({a}){op}({b})")),
            (
                inner.clone(),
                prop::sample::select(vec!["sin", "cos", "exp", "log", "sqrt", "tan", "abs"])
            )
                .prop_map(|(a, f)| format!("{f}({a})")),
            inner.prop_map(|a| format!("-{a}")),
        ]
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,200}") {
        let _ = Expr::parse(&text, &["t"]);
        if let Ok(e) = TimeExpr::parse(&text, "t") {
            let _ = e.eval(0.5);
        }
    }

    #[test]
    fn operator_soup_never_panics(text in "[-+*/^()t0-9.e ]{0,300}") {
        if let Ok(e) = TimeExpr::parse(&text, "t") {
            let _ = e.eval(1.0);
        }
    }

    #[test]
    fn grammar_expressions_evaluate_or_fail_cleanly(text in grammar(), t in -1e3f64..1e3) {
        match TimeExpr::parse(&text, "t") {
            Ok(e) => {
                let j = e.eval(t);
                // Finite or not, each part is a plain f64; a finite value
                // has a derivative that is a number or non-finite, never a panic.
                let _ = (j.v.is_finite(), j.d1.is_finite(), j.d2.is_finite());
            }
            Err(err) => prop_assert!(!err.to_string().is_empty()),
        }
    }

    #[test]
    fn deep_nesting_and_long_chains_are_bounded(depth in 0usize..200, n in 0usize..20_000) {
        let nested = format!("{}t{}", "sin(".repeat(depth), ")".repeat(depth));
        let _ = TimeExpr::parse(&nested, "t").map(|e| e.eval(0.3));
        let minus = format!("{}t", "-".repeat(n));
        let _ = TimeExpr::parse(&minus, "t").map(|e| e.eval(0.3));
        let tower = vec!["t"; n % 200 + 1].join("^");
        let _ = TimeExpr::parse(&tower, "t").map(|e| e.eval(1.1));
    }
}
