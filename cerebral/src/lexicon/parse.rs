//! TOML → validated [`Sign`]s. Every error names the file, the sign and the field.

use serde::Deserialize;

use super::{
    Direction, HandConfig, HandPoint, Hands, HandshapeInventory, Location, Motion, Offset, Plane,
    Segment, Sign, SignKind, Site, Target,
};
use crate::error::LexiconError;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    language: Option<String>,
    #[serde(default)]
    kind: Option<String>,
    #[serde(default, rename = "sign")]
    signs: Vec<toml::Value>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSign {
    gloss: String,
    #[serde(default)]
    language: Option<String>,
    words: Vec<String>,
    #[serde(default)]
    kind: Option<String>,
    #[serde(default)]
    hands: Option<String>,
    handshape: String,
    location: RawLocation,
    #[serde(default)]
    contact: Option<String>,
    palm: String,
    fingers: String,
    #[serde(default)]
    base: Option<RawHand>,
    #[serde(default)]
    movement: Vec<RawSegment>,
    #[serde(default)]
    repeat: Option<u32>,
    #[serde(default)]
    hold_start: Option<f64>,
    #[serde(default)]
    hold_end: Option<f64>,
    #[serde(default)]
    notes: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHand {
    handshape: String,
    location: RawLocation,
    #[serde(default)]
    contact: Option<String>,
    palm: String,
    fingers: String,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum RawLocation {
    Name(String),
    Table(RawLocationTable),
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawOffset {
    #[serde(default)]
    up: f64,
    #[serde(default)]
    down: f64,
    #[serde(default)]
    forward: f64,
    #[serde(default)]
    back: f64,
    #[serde(default)]
    ipsi: f64,
    #[serde(default)]
    contra: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLocationTable {
    site: String,
    #[serde(default)]
    up: f64,
    #[serde(default)]
    down: f64,
    #[serde(default)]
    forward: f64,
    #[serde(default)]
    back: f64,
    #[serde(default)]
    ipsi: f64,
    #[serde(default)]
    contra: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSegment {
    #[serde(rename = "type")]
    kind: String,
    #[serde(default)]
    duration: Option<f64>,
    #[serde(default)]
    to: Option<RawLocation>,
    #[serde(default)]
    by: Option<RawOffset>,
    #[serde(default)]
    bulge: Option<String>,
    #[serde(default)]
    height: Option<f64>,
    #[serde(default)]
    plane: Option<String>,
    #[serde(default)]
    radius: Option<f64>,
    #[serde(default)]
    turns: Option<f64>,
    #[serde(default)]
    clockwise: Option<bool>,
    #[serde(default)]
    count: Option<u32>,
    #[serde(default)]
    distance: Option<f64>,
    #[serde(default)]
    direction: Option<String>,
    #[serde(default)]
    amplitude: Option<f64>,
    #[serde(default)]
    angle: Option<f64>,
    #[serde(default)]
    handshape: Option<String>,
    #[serde(default)]
    palm: Option<String>,
    #[serde(default)]
    fingers: Option<String>,
}

/// Default holds of lexical signs and of letters \[s\].
const LEXICAL_HOLD: f64 = 0.08;
const LETTER_HOLD: f64 = 0.12;
/// The largest offset from a site \[m\].
const MAX_OFFSET: f64 = 0.45;

struct Ctx<'a> {
    source: &'a str,
    sign: String,
    handshapes: &'a HandshapeInventory,
}

impl Ctx<'_> {
    fn err(&self, field: impl Into<String>, detail: impl Into<String>) -> LexiconError {
        LexiconError::Sign {
            source_name: self.source.into(),
            sign: self.sign.clone(),
            field: field.into(),
            detail: detail.into(),
        }
    }

    fn handshape(&self, field: &str, name: &str) -> Result<String, LexiconError> {
        if self.handshapes.get(name).is_some() {
            Ok(name.to_owned())
        } else {
            Err(self.err(field, format!("unknown handshape {name:?}")))
        }
    }

    fn direction(&self, field: &str, text: &str) -> Result<Direction, LexiconError> {
        Direction::parse(text).map_err(|d| self.err(field, d))
    }

    fn offset(&self, field: &str, o: &RawOffset) -> Result<Offset, LexiconError> {
        let off = Offset {
            ipsi: o.ipsi - o.contra,
            up: o.up - o.down,
            forward: o.forward - o.back,
        };
        let values = [o.ipsi, o.contra, o.up, o.down, o.forward, o.back];
        if values.iter().any(|v| !v.is_finite()) {
            return Err(self.err(field, "offsets must be finite"));
        }
        if off.norm() > MAX_OFFSET {
            return Err(self.err(
                field,
                format!("offset of {:.3} m exceeds {MAX_OFFSET} m", off.norm()),
            ));
        }
        Ok(off)
    }

    fn location(&self, field: &str, raw: &RawLocation) -> Result<Location, LexiconError> {
        let (name, offset) = match raw {
            RawLocation::Name(n) => (n.as_str(), Offset::default()),
            RawLocation::Table(t) => (
                t.site.as_str(),
                self.offset(
                    field,
                    &RawOffset {
                        up: t.up,
                        down: t.down,
                        forward: t.forward,
                        back: t.back,
                        ipsi: t.ipsi,
                        contra: t.contra,
                    },
                )?,
            ),
        };
        let site = Site::parse(name).ok_or_else(|| {
            let names: Vec<&str> = Site::ALL.iter().map(|(_, n)| *n).collect();
            self.err(
                field,
                format!(
                    "unknown location {name:?} (expected one of {})",
                    names.join(", ")
                ),
            )
        })?;
        Ok(Location { site, offset })
    }

    fn contact(&self, field: &str, raw: Option<&str>) -> Result<HandPoint, LexiconError> {
        match raw {
            None => Ok(HandPoint::Palm),
            Some(n) => HandPoint::parse(n).ok_or_else(|| {
                let names: Vec<&str> = HandPoint::ALL.iter().map(|(_, n)| *n).collect();
                self.err(
                    field,
                    format!(
                        "unknown hand point {n:?} (expected one of {})",
                        names.join(", ")
                    ),
                )
            }),
        }
    }

    fn orientation(
        &self,
        field: &str,
        palm: Direction,
        fingers: Direction,
    ) -> Result<(), LexiconError> {
        if palm.dot(&fingers).abs() > 0.7072 {
            return Err(self.err(
                field,
                format!(
                    "palm and finger directions are {:.0}° apart; they must be 45° to 135° \
                     apart (a palm cannot face where the hand points)",
                    palm.dot(&fingers).clamp(-1.0, 1.0).acos().to_degrees()
                ),
            ));
        }
        Ok(())
    }

    fn hand(&self, prefix: &str, raw: &RawHand) -> Result<HandConfig, LexiconError> {
        let palm = self.direction(&format!("{prefix}palm"), &raw.palm)?;
        let fingers = self.direction(&format!("{prefix}fingers"), &raw.fingers)?;
        self.orientation(&format!("{prefix}palm"), palm, fingers)?;
        Ok(HandConfig {
            handshape: self.handshape(&format!("{prefix}handshape"), &raw.handshape)?,
            location: self.location(&format!("{prefix}location"), &raw.location)?,
            contact: self.contact(&format!("{prefix}contact"), raw.contact.as_deref())?,
            palm,
            fingers,
        })
    }
}

fn positive(ctx: &Ctx<'_>, field: &str, v: f64, max: f64) -> Result<f64, LexiconError> {
    if v.is_finite() && v > 0.0 && v <= max {
        Ok(v)
    } else {
        Err(ctx.err(field, format!("{v} is outside (0, {max}]")))
    }
}

fn count(ctx: &Ctx<'_>, field: &str, v: Option<u32>, default: u32) -> Result<u32, LexiconError> {
    let c = v.unwrap_or(default);
    if (1..=8).contains(&c) {
        Ok(c)
    } else {
        Err(ctx.err(field, format!("count {c} is outside 1..=8")))
    }
}

/// Lower case, trimmed, single spaces.
pub(crate) fn normalize_words(w: &str) -> String {
    w.split_whitespace()
        .map(str::to_lowercase)
        .collect::<Vec<_>>()
        .join(" ")
}

pub(super) fn parse_signs(
    source: &str,
    text: &str,
    handshapes: &HandshapeInventory,
) -> Result<Vec<Sign>, LexiconError> {
    let file: RawFile = toml::from_str(text).map_err(|e| LexiconError::Syntax {
        source_name: source.into(),
        detail: e.to_string(),
    })?;
    let _ = file.name;
    let mut out = Vec::with_capacity(file.signs.len());
    for (i, value) in file.signs.into_iter().enumerate() {
        let label = value
            .get("gloss")
            .and_then(|g| g.as_str())
            .map(str::to_owned)
            .unwrap_or_else(|| format!("#{i}"));
        let ctx = Ctx {
            source,
            sign: label,
            handshapes,
        };
        let raw: RawSign = value
            .try_into()
            .map_err(|e: toml::de::Error| ctx.err("(fields)", e.message().to_owned()))?;
        out.push(sign(
            &ctx,
            raw,
            file.language.as_deref(),
            file.kind.as_deref(),
        )?);
    }
    Ok(out)
}

fn sign(
    ctx: &Ctx<'_>,
    raw: RawSign,
    file_language: Option<&str>,
    file_kind: Option<&str>,
) -> Result<Sign, LexiconError> {
    let gloss = raw.gloss.trim().to_owned();
    if gloss.is_empty() || gloss.chars().any(char::is_whitespace) {
        return Err(ctx.err("gloss", "must be non-empty without spaces"));
    }
    let language = raw
        .language
        .as_deref()
        .or(file_language)
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .ok_or_else(|| ctx.err("language", "missing (set it on the sign or the file)"))?
        .to_owned();
    let kind = match raw.kind.as_deref().or(file_kind).unwrap_or("lexical") {
        "lexical" => SignKind::Lexical,
        "letter" => SignKind::Letter,
        other => {
            return Err(ctx.err(
                "kind",
                format!("unknown kind {other:?} (lexical or letter)"),
            ))
        }
    };
    if raw.words.is_empty() {
        return Err(ctx.err("words", "at least one word is needed"));
    }
    let words: Vec<String> = raw.words.iter().map(|w| normalize_words(w)).collect();
    if let Some(i) = words.iter().position(String::is_empty) {
        return Err(ctx.err(format!("words[{i}]"), "empty word"));
    }
    let hands = match raw.hands.as_deref().unwrap_or("one") {
        "one" => Hands::One,
        "both" => Hands::Both,
        "alternating" => Hands::Alternating,
        "base" => Hands::Base,
        other => {
            return Err(ctx.err(
                "hands",
                format!("unknown {other:?} (one, both, alternating or base)"),
            ))
        }
    };
    let dominant = ctx.hand(
        "",
        &RawHand {
            handshape: raw.handshape,
            location: raw.location,
            contact: raw.contact,
            palm: raw.palm,
            fingers: raw.fingers,
        },
    )?;
    let base = match (&raw.base, hands) {
        (Some(b), Hands::Base) => {
            let b = ctx.hand("base.", b)?;
            if b.location.site.on_base_hand() {
                return Err(ctx.err("base.location", "the base hand cannot be on itself"));
            }
            Some(b)
        }
        (None, Hands::Base) => {
            return Err(ctx.err("base", "hands = \"base\" needs a base hand"));
        }
        (Some(_), _) => {
            return Err(ctx.err("base", "a base hand needs hands = \"base\""));
        }
        (None, _) => None,
    };
    let uses_base = |loc: &Location| loc.site.on_base_hand();
    if uses_base(&dominant.location) && base.is_none() {
        return Err(ctx.err(
            "location",
            format!(
                "{} is on the base hand, which needs hands = \"base\"",
                dominant.location.site
            ),
        ));
    }
    let mut movement = Vec::with_capacity(raw.movement.len());
    let (mut palm, mut fingers) = (dominant.palm, dominant.fingers);
    for (k, s) in raw.movement.iter().enumerate() {
        let f = |name: &str| format!("movement[{k}].{name}");
        let seg = segment(ctx, k, s)?;
        if let Motion::Straight {
            target: Target::To(loc),
        }
        | Motion::Arc {
            target: Target::To(loc),
            ..
        } = seg.motion
        {
            if uses_base(&loc) && base.is_none() {
                return Err(ctx.err(
                    f("to"),
                    format!(
                        "{} is on the base hand, which needs hands = \"base\"",
                        loc.site
                    ),
                ));
            }
        }
        if let Some(p) = seg.palm {
            palm = p;
        }
        if let Some(d) = seg.fingers {
            fingers = d;
        }
        if seg.palm.is_some() || seg.fingers.is_some() {
            ctx.orientation(&f("palm"), palm, fingers)?;
        }
        movement.push(seg);
    }
    let repeat = count(ctx, "repeat", raw.repeat, 1)?;
    if repeat > 1 && movement.is_empty() {
        return Err(ctx.err("repeat", "a sign without movement cannot repeat"));
    }
    let default_hold = match kind {
        SignKind::Lexical => LEXICAL_HOLD,
        SignKind::Letter => LETTER_HOLD,
    };
    let hold = |field: &str, v: Option<f64>| -> Result<f64, LexiconError> {
        let v = v.unwrap_or(default_hold);
        if v.is_finite() && (0.0..=2.0).contains(&v) {
            Ok(v)
        } else {
            Err(ctx.err(field, format!("{v} s is outside [0, 2]")))
        }
    };
    let hold_start = hold("hold_start", raw.hold_start)?;
    let hold_end = hold("hold_end", raw.hold_end)?;
    if movement.is_empty() && hold_start + hold_end <= 0.0 {
        return Err(ctx.err("hold_start", "a sign without movement needs a hold"));
    }
    Ok(Sign {
        gloss,
        language,
        words,
        kind,
        hands,
        dominant,
        base,
        movement,
        repeat,
        hold_start,
        hold_end,
        notes: raw.notes,
    })
}

// One match arm per movement type, each reading and checking its own parameters.
#[allow(clippy::too_many_lines)]
fn segment(ctx: &Ctx<'_>, k: usize, s: &RawSegment) -> Result<Segment, LexiconError> {
    let f = |name: &str| format!("movement[{k}].{name}");
    let target = |s: &RawSegment| -> Result<Target, LexiconError> {
        match (&s.to, &s.by) {
            (Some(to), None) => Ok(Target::To(ctx.location(&f("to"), to)?)),
            (None, Some(by)) => {
                let o = ctx.offset(&f("by"), by)?;
                if o.is_zero() {
                    return Err(ctx.err(f("by"), "a zero displacement"));
                }
                Ok(Target::By(o))
            }
            (Some(_), Some(_)) => Err(ctx.err(f("to"), "give `to` or `by`, not both")),
            (None, None) => Err(ctx.err(f("to"), "missing: give `to` (a location) or `by`")),
        }
    };
    let allowed: &[&str];
    let (motion, default_duration) = match s.kind.as_str() {
        "hold" => {
            allowed = &[];
            (Motion::Hold, 0.2)
        }
        "straight" => {
            allowed = &["to", "by"];
            (Motion::Straight { target: target(s)? }, 0.3)
        }
        "arc" => {
            allowed = &["to", "by", "bulge", "height"];
            let bulge = ctx.direction(&f("bulge"), s.bulge.as_deref().unwrap_or("up"))?;
            let height = positive(ctx, &f("height"), s.height.unwrap_or(0.05), 0.3)?;
            (
                Motion::Arc {
                    target: target(s)?,
                    bulge,
                    height,
                },
                0.35,
            )
        }
        "circle" => {
            allowed = &["plane", "radius", "turns", "clockwise"];
            let plane = match s.plane.as_deref().unwrap_or("frontal") {
                "frontal" => Plane::Frontal,
                "horizontal" => Plane::Horizontal,
                "sagittal" => Plane::Sagittal,
                other => {
                    return Err(ctx.err(
                        f("plane"),
                        format!("unknown plane {other:?} (frontal, horizontal, sagittal)"),
                    ))
                }
            };
            let radius = positive(ctx, &f("radius"), s.radius.unwrap_or(0.05), 0.3)?;
            let turns = positive(ctx, &f("turns"), s.turns.unwrap_or(1.0), 4.0)?;
            (
                Motion::Circle {
                    plane,
                    radius,
                    turns,
                    clockwise: s.clockwise.unwrap_or(true),
                },
                0.5 * turns,
            )
        }
        "tap" => {
            allowed = &["count", "distance", "direction"];
            let c = count(ctx, &f("count"), s.count, 2)?;
            let direction = s
                .direction
                .as_deref()
                .map(|d| ctx.direction(&f("direction"), d))
                .transpose()?;
            (
                Motion::Tap {
                    count: c,
                    distance: positive(ctx, &f("distance"), s.distance.unwrap_or(0.03), 0.2)?,
                    direction,
                },
                0.18 * c as f64,
            )
        }
        "wiggle" => {
            allowed = &["count", "amplitude"];
            let c = count(ctx, &f("count"), s.count, 2)?;
            let amp = positive(ctx, &f("amplitude"), s.amplitude.unwrap_or(25.0), 60.0)?;
            (
                Motion::Wiggle {
                    count: c,
                    amplitude: amp.to_radians(),
                },
                0.25 * c as f64,
            )
        }
        "twist" => {
            allowed = &["angle"];
            let a = s
                .angle
                .ok_or_else(|| ctx.err(f("angle"), "missing (degrees)"))?;
            if !(a.is_finite() && a != 0.0 && a.abs() <= 180.0) {
                return Err(ctx.err(f("angle"), format!("{a}° is not in [-180°, 180°] \\ 0")));
            }
            (
                Motion::Twist {
                    angle: a.to_radians(),
                },
                0.3,
            )
        }
        "nod" => {
            allowed = &["count", "angle"];
            let c = count(ctx, &f("count"), s.count, 2)?;
            let a = positive(ctx, &f("angle"), s.angle.unwrap_or(30.0), 80.0)?;
            (
                Motion::Nod {
                    count: c,
                    angle: a.to_radians(),
                },
                0.22 * c as f64,
            )
        }
        "shake" => {
            allowed = &["count", "distance", "direction"];
            let c = count(ctx, &f("count"), s.count, 2)?;
            let direction =
                ctx.direction(&f("direction"), s.direction.as_deref().unwrap_or("ipsi"))?;
            (
                Motion::Shake {
                    count: c,
                    distance: positive(ctx, &f("distance"), s.distance.unwrap_or(0.03), 0.2)?,
                    direction,
                },
                0.2 * c as f64,
            )
        }
        other => {
            return Err(ctx.err(
                f("type"),
                format!(
                    "unknown movement {other:?} (hold, straight, arc, circle, tap, wiggle, \
                     twist, nod, shake)"
                ),
            ))
        }
    };
    // Parameters that this movement type does not take are an error, not silently ignored.
    let given = [
        ("to", s.to.is_some()),
        ("by", s.by.is_some()),
        ("bulge", s.bulge.is_some()),
        ("height", s.height.is_some()),
        ("plane", s.plane.is_some()),
        ("radius", s.radius.is_some()),
        ("turns", s.turns.is_some()),
        ("clockwise", s.clockwise.is_some()),
        ("count", s.count.is_some()),
        ("distance", s.distance.is_some()),
        ("direction", s.direction.is_some()),
        ("amplitude", s.amplitude.is_some()),
        ("angle", s.angle.is_some()),
    ];
    if let Some((name, _)) = given.iter().find(|(n, g)| *g && !allowed.contains(n)) {
        return Err(ctx.err(f(name), format!("a {} movement takes no `{name}`", s.kind)));
    }
    let duration = positive(
        ctx,
        &f("duration"),
        s.duration.unwrap_or(default_duration),
        3.0,
    )?;
    Ok(Segment {
        motion,
        duration,
        handshape: s
            .handshape
            .as_deref()
            .map(|h| ctx.handshape(&f("handshape"), h))
            .transpose()?,
        palm: s
            .palm
            .as_deref()
            .map(|d| ctx.direction(&f("palm"), d))
            .transpose()?,
        fingers: s
            .fingers
            .as_deref()
            .map(|d| ctx.direction(&f("fingers"), d))
            .transpose()?,
    })
}
