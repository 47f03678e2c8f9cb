//! The formulas of algebraic conversions: `X` (or `x`, `X1`) the raw value, numbers, `+ - * /`,
//! `^` or `**` (power, right-associative), unary minus, parentheses and the functions `sqrt`,
//! `abs`, `exp`, `ln`, `log` (natural), `log10`, `sin`, `cos`, `tan`. Parsed once into a tree;
//! anything else is refused with the position of the first character not understood.

/// A parsed formula.
#[derive(Debug, Clone, PartialEq)]
pub enum Formula {
    X,
    Number(f64),
    Neg(Box<Formula>),
    Binary(char, Box<Formula>, Box<Formula>),
    Call(Func, Box<Formula>),
}

/// A function of one argument.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Func {
    Sqrt,
    Abs,
    Exp,
    Ln,
    Log10,
    Sin,
    Cos,
    Tan,
}

impl Formula {
    /// Parses `text`; the error names what was expected and where.
    pub fn parse(text: &str) -> Result<Formula, String> {
        let mut p = Parser {
            s: text.as_bytes(),
            at: 0,
        };
        let f = p.sum()?;
        p.space();
        if p.at != p.s.len() {
            return Err(format!(
                "unexpected `{}` at character {}",
                p.s[p.at] as char,
                p.at + 1
            ));
        }
        Ok(f)
    }

    /// The formula's value at raw value `x`.
    pub fn eval(&self, x: f64) -> f64 {
        match self {
            Formula::X => x,
            Formula::Number(v) => *v,
            Formula::Neg(a) => -a.eval(x),
            Formula::Binary(op, a, b) => {
                let (a, b) = (a.eval(x), b.eval(x));
                match op {
                    '+' => a + b,
                    '-' => a - b,
                    '*' => a * b,
                    '/' => a / b,
                    _ => a.powf(b),
                }
            }
            Formula::Call(f, a) => {
                let a = a.eval(x);
                match f {
                    Func::Sqrt => a.sqrt(),
                    Func::Abs => a.abs(),
                    Func::Exp => a.exp(),
                    Func::Ln => a.ln(),
                    Func::Log10 => a.log10(),
                    Func::Sin => a.sin(),
                    Func::Cos => a.cos(),
                    Func::Tan => a.tan(),
                }
            }
        }
    }
}

struct Parser<'a> {
    s: &'a [u8],
    at: usize,
}

impl Parser<'_> {
    fn space(&mut self) {
        while self.s.get(self.at).is_some_and(u8::is_ascii_whitespace) {
            self.at += 1;
        }
    }

    fn peek(&mut self) -> Option<u8> {
        self.space();
        self.s.get(self.at).copied()
    }

    fn sum(&mut self) -> Result<Formula, String> {
        let mut left = self.product()?;
        while let Some(op @ (b'+' | b'-')) = self.peek() {
            self.at += 1;
            let right = self.product()?;
            left = Formula::Binary(op as char, Box::new(left), Box::new(right));
        }
        Ok(left)
    }

    fn product(&mut self) -> Result<Formula, String> {
        let mut left = self.unary()?;
        loop {
            match self.peek() {
                Some(b'*') if self.s.get(self.at + 1) != Some(&b'*') => {}
                Some(b'/') => {}
                _ => return Ok(left),
            }
            let op = self.s[self.at] as char;
            self.at += 1;
            let right = self.unary()?;
            left = Formula::Binary(op, Box::new(left), Box::new(right));
        }
    }

    fn unary(&mut self) -> Result<Formula, String> {
        match self.peek() {
            Some(b'-') => {
                self.at += 1;
                Ok(Formula::Neg(Box::new(self.unary()?)))
            }
            Some(b'+') => {
                self.at += 1;
                self.unary()
            }
            _ => self.power(),
        }
    }

    fn power(&mut self) -> Result<Formula, String> {
        let base = self.atom()?;
        let width = match (self.peek(), self.s.get(self.at + 1)) {
            (Some(b'^'), _) => 1,
            (Some(b'*'), Some(b'*')) => 2,
            _ => return Ok(base),
        };
        self.at += width;
        let exponent = self.unary()?;
        Ok(Formula::Binary('^', Box::new(base), Box::new(exponent)))
    }

    fn atom(&mut self) -> Result<Formula, String> {
        let start = match self.peek() {
            Some(_) => self.at,
            None => return Err("unexpected end of the formula".to_string()),
        };
        let c = self.s[start];
        if c == b'(' {
            self.at += 1;
            let inner = self.sum()?;
            if self.peek() != Some(b')') {
                return Err(format!("expected `)` at character {}", self.at + 1));
            }
            self.at += 1;
            return Ok(inner);
        }
        if c.is_ascii_digit() || c == b'.' {
            while self
                .s
                .get(self.at)
                .is_some_and(|b| b.is_ascii_digit() || *b == b'.')
            {
                self.at += 1;
            }
            if self
                .s
                .get(self.at)
                .is_some_and(|b| *b == b'e' || *b == b'E')
            {
                let save = self.at;
                self.at += 1;
                if self
                    .s
                    .get(self.at)
                    .is_some_and(|b| *b == b'+' || *b == b'-')
                {
                    self.at += 1;
                }
                if self.s.get(self.at).is_some_and(u8::is_ascii_digit) {
                    while self.s.get(self.at).is_some_and(u8::is_ascii_digit) {
                        self.at += 1;
                    }
                } else {
                    self.at = save;
                }
            }
            let text = String::from_utf8_lossy(&self.s[start..self.at]);
            return text
                .parse()
                .map(Formula::Number)
                .map_err(|_| format!("bad number `{text}` at character {}", start + 1));
        }
        if c.is_ascii_alphabetic() {
            while self
                .s
                .get(self.at)
                .is_some_and(|b| b.is_ascii_alphanumeric())
            {
                self.at += 1;
            }
            let name = String::from_utf8_lossy(&self.s[start..self.at]).to_string();
            if name == "X" || name == "x" || name == "X1" {
                return Ok(Formula::X);
            }
            let func = match name.as_str() {
                "sqrt" => Func::Sqrt,
                "abs" => Func::Abs,
                "exp" => Func::Exp,
                "ln" | "log" => Func::Ln,
                "log10" => Func::Log10,
                "sin" => Func::Sin,
                "cos" => Func::Cos,
                "tan" => Func::Tan,
                _ => return Err(format!("unknown name `{name}` at character {}", start + 1)),
            };
            if self.peek() != Some(b'(') {
                return Err(format!(
                    "expected `(` after `{name}` at character {}",
                    self.at + 1
                ));
            }
            let arg = self.atom()?;
            return Ok(Formula::Call(func, Box::new(arg)));
        }
        Err(format!(
            "unexpected `{}` at character {}",
            c as char,
            start + 1
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evaluates_by_hand() {
        let f = Formula::parse("2 * X ^ 2 - (X + 1) / 4").unwrap();
        // 2·9 − 4/4 = 17.
        assert_eq!(f.eval(3.0), 17.0);
        assert_eq!(Formula::parse("-X**2").unwrap().eval(3.0), -9.0);
        assert_eq!(Formula::parse("sqrt(X) + 1e1").unwrap().eval(16.0), 14.0);
        assert_eq!(Formula::parse("2^3^2").unwrap().eval(0.0), 512.0);
    }

    #[test]
    fn refuses_what_it_does_not_know() {
        assert!(Formula::parse("X +").unwrap_err().contains("end"));
        assert!(Formula::parse("foo(X)").unwrap_err().contains("`foo`"));
        assert!(Formula::parse("X ) ").unwrap_err().contains("character 3"));
    }
}
