//! The 19 categories of the paper (Table 1), default sizes (SPEC Appendix A), aliases,
//! user size overrides, and object-list parsing.

use crate::error::{Error, Result};
use crate::math::Vector3;
use std::path::Path;
use std::str::FromStr;

/// One of the paper's 19 object categories.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    serde::Serialize,
    serde::Deserialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
#[allow(missing_docs)]
pub enum Category {
    Book,
    CleanTool,
    Laptop,
    Monitor,
    Keyboard,
    Mouse,
    Pen,
    Deco,
    Dishware,
    Pan,
    Cushion,
    Tv,
    DeskLight,
    FloorLight,
    Utensil,
    Food,
    Shoe,
    Remote,
    Phone,
}

/// Facts about a category.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CategoryInfo {
    /// Canonical snake_case name.
    pub name: &'static str,
    /// Default box (w, d, h), metres.
    pub size: Vector3,
    /// Whether local +y is a meaningful front.
    pub has_front: bool,
    /// Whether instances may rest on one another.
    pub stacks: bool,
}

/// (category, name, w, d, h, front, stacks): SPEC Appendix A. Stacking: books,
/// dishware (plates, bowls), cushions (on a sofa), food (boxes, tins), pans (in a
/// cupboard) and shoes (boxes) stack; electronics, lights, decorations, tools and
/// small loose things (pen, utensil, remote, phone) do not.
#[rustfmt::skip]
const TABLE: [(Category, &str, f32, f32, f32, bool, bool); 19] = [
    (Category::Book,       "book",        0.16,  0.24, 0.03, false, true),
    (Category::CleanTool,  "clean_tool",  0.10,  0.10, 0.25, false, false),
    (Category::Laptop,     "laptop",      0.34,  0.24, 0.23, true,  false),
    (Category::Monitor,    "monitor",     0.55,  0.20, 0.45, true,  false),
    (Category::Keyboard,   "keyboard",    0.45,  0.15, 0.03, true,  false),
    (Category::Mouse,      "mouse",       0.06,  0.11, 0.04, true,  false),
    (Category::Pen,        "pen",         0.14,  0.02, 0.02, false, false),
    (Category::Deco,       "deco",        0.15,  0.15, 0.30, false, false),
    (Category::Dishware,   "dishware",    0.25,  0.25, 0.04, false, true),
    (Category::Pan,        "pan",         0.45,  0.28, 0.08, true,  true),
    (Category::Cushion,    "cushion",     0.45,  0.45, 0.15, false, true),
    (Category::Tv,         "tv",          1.00,  0.25, 0.65, true,  false),
    (Category::DeskLight,  "desk_light",  0.20,  0.20, 0.45, true,  false),
    (Category::FloorLight, "floor_light", 0.35,  0.35, 1.60, false, false),
    (Category::Utensil,    "utensil",     0.20,  0.03, 0.02, false, false),
    (Category::Food,       "food",        0.20,  0.20, 0.10, false, true),
    (Category::Shoe,       "shoe",        0.30,  0.30, 0.12, true,  true),
    (Category::Remote,     "remote",      0.05,  0.18, 0.02, false, false),
    (Category::Phone,      "phone",       0.075, 0.15, 0.01, false, false),
];

/// Other names for the categories, after normalisation (lower case, spaces and
/// hyphens as `_`). Common English names, plus the Housekeep object names
/// (`../shared/data/housekeep/objects.txt`) that clearly belong to one category.
/// A `notebook` is a paper notebook (a book); say `laptop` for the computer.
/// A bare `lamp` is a desk light (say `floor_lamp` for the tall one). Names that fit
/// no category well (`tablet`, `computer`, `controller`) are left out on purpose.
#[rustfmt::skip]
pub const ALIASES: &[(&str, Category)] = &[
    // book
    ("notebook", Category::Book), ("magazine", Category::Book), ("novel", Category::Book),
    ("textbook", Category::Book), ("folder", Category::Book), ("binder", Category::Book),
    // clean_tool
    ("sponge", Category::CleanTool), ("spray", Category::CleanTool), ("brush", Category::CleanTool),
    ("cleaner", Category::CleanTool), ("detergent", Category::CleanTool),
    ("spray_bottle", Category::CleanTool), ("bleach_cleanser", Category::CleanTool),
    ("dustpan_and_brush", Category::CleanTool), ("dustpan", Category::CleanTool),
    ("soap_dispenser", Category::CleanTool), ("dish_soap", Category::CleanTool),
    ("washcloth", Category::CleanTool), ("cleaning_tool", Category::CleanTool),
    // laptop
    ("notebook_computer", Category::Laptop), ("macbook", Category::Laptop),
    ("laptop_computer", Category::Laptop),
    // monitor
    ("computer_screen", Category::Monitor), ("display", Category::Monitor),
    ("screen", Category::Monitor), ("computer_monitor", Category::Monitor),
    // keyboard
    ("computer_keyboard", Category::Keyboard),
    // mouse
    ("computer_mouse", Category::Mouse), ("mice", Category::Mouse),
    // pen
    ("pencil", Category::Pen), ("marker", Category::Pen), ("large_marker", Category::Pen),
    ("crayon", Category::Pen), ("highlighter", Category::Pen), ("ballpoint", Category::Pen),
    // deco
    ("plant", Category::Deco), ("vase", Category::Deco), ("figure", Category::Deco),
    ("figurine", Category::Deco), ("statue", Category::Deco), ("sculpture", Category::Deco),
    ("decoration", Category::Deco), ("ornament", Category::Deco), ("potted_plant", Category::Deco),
    ("plant_container", Category::Deco), ("picture_frame", Category::Deco),
    ("photo_frame", Category::Deco), ("candle_holder", Category::Deco), ("candle", Category::Deco),
    ("action_figure", Category::Deco), ("android_figure", Category::Deco),
    ("stuffed_toy", Category::Deco), ("clock", Category::Deco),
    // dishware
    ("mug", Category::Dishware), ("plate", Category::Dishware), ("bowl", Category::Dishware),
    ("cup", Category::Dishware), ("dish", Category::Dishware), ("saucer", Category::Dishware),
    ("glass", Category::Dishware), ("tumbler", Category::Dishware), ("ramekin", Category::Dishware),
    ("casserole_dish", Category::Dishware), ("teacup", Category::Dishware),
    ("coffee_mug", Category::Dishware), ("butter_dish", Category::Dishware),
    // pan
    ("frying_pan", Category::Pan), ("pot", Category::Pan), ("skillet", Category::Pan),
    ("saute_pan", Category::Pan), ("saucepan", Category::Pan), ("wok", Category::Pan),
    ("cake_pan", Category::Pan), ("bundt_pan", Category::Pan), ("dutch_oven", Category::Pan),
    ("cooking_pot", Category::Pan),
    // cushion
    ("pillow", Category::Cushion), ("throw_pillow", Category::Cushion),
    ("neck_rest", Category::Cushion),
    // tv
    ("television", Category::Tv), ("tv_set", Category::Tv), ("flat_screen", Category::Tv),
    // desk_light
    ("lamp", Category::DeskLight), ("table_lamp", Category::DeskLight),
    ("desk_lamp", Category::DeskLight), ("reading_lamp", Category::DeskLight),
    // floor_light
    ("floor_lamp", Category::FloorLight), ("standing_lamp", Category::FloorLight),
    // utensil
    ("fork", Category::Utensil), ("knife", Category::Utensil), ("spoon", Category::Utensil),
    ("spatula", Category::Utensil), ("chopsticks", Category::Utensil),
    ("ladle", Category::Utensil), ("whisk", Category::Utensil), ("cutlery", Category::Utensil),
    ("silverware", Category::Utensil), ("honey_dipper", Category::Utensil),
    ("can_opener", Category::Utensil),
    // food
    ("fruit", Category::Food), ("snack", Category::Food), ("apple", Category::Food),
    ("banana", Category::Food), ("orange", Category::Food), ("lemon", Category::Food),
    ("peach", Category::Food), ("pear", Category::Food), ("plum", Category::Food),
    ("strawberry", Category::Food), ("bread", Category::Food), ("cereal", Category::Food),
    ("candy", Category::Food), ("candy_bar", Category::Food), ("chocolate", Category::Food),
    ("chocolate_box", Category::Food), ("cracker_box", Category::Food), ("donut", Category::Food),
    ("snack_cake", Category::Food), ("fruit_snack", Category::Food), ("sugar_box", Category::Food),
    ("pudding_box", Category::Food), ("gelatin_box", Category::Food), ("cake_mix", Category::Food),
    ("master_chef_can", Category::Food), ("potted_meat_can", Category::Food),
    ("tomato_soup_can", Category::Food), ("herring_fillets", Category::Food),
    ("canned_food", Category::Food),
    // shoe
    ("sneaker", Category::Shoe), ("boot", Category::Shoe), ("slipper", Category::Shoe),
    ("sandal", Category::Shoe),
    // remote
    ("tv_remote", Category::Remote), ("remote_control", Category::Remote),
    ("remote_controller", Category::Remote),
    // phone
    ("cellphone", Category::Phone), ("cell_phone", Category::Phone), ("mobile", Category::Phone),
    ("mobile_phone", Category::Phone), ("smartphone", Category::Phone),
    ("telephone", Category::Phone), ("iphone", Category::Phone),
];

impl Category {
    /// All 19 categories, in the paper's order.
    pub const ALL: [Category; 19] = [
        Category::Book,
        Category::CleanTool,
        Category::Laptop,
        Category::Monitor,
        Category::Keyboard,
        Category::Mouse,
        Category::Pen,
        Category::Deco,
        Category::Dishware,
        Category::Pan,
        Category::Cushion,
        Category::Tv,
        Category::DeskLight,
        Category::FloorLight,
        Category::Utensil,
        Category::Food,
        Category::Shoe,
        Category::Remote,
        Category::Phone,
    ];

    /// Position in [`Category::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Canonical snake_case name (`"desk_light"`).
    pub fn name(self) -> &'static str {
        TABLE[self.index()].1
    }

    /// Default facts (SPEC Appendix A).
    pub fn info(self) -> CategoryInfo {
        let (_, name, w, d, h, has_front, stacks) = TABLE[self.index()];
        CategoryInfo {
            name,
            size: Vector3::new(w, d, h),
            has_front,
            stacks,
        }
    }

    /// The category a name means: a category name or an alias, case-insensitive,
    /// spaces and hyphens read as `_`, English plurals accepted (`"Books"`,
    /// `"knives"`, `"remote controls"`). Unknown names give
    /// [`Error::UnknownCategory`] with the nearest known name when one is close.
    pub fn parse(name: &str) -> Result<Category> {
        let norm = normalise(name);
        for form in singular_forms(&norm) {
            if let Some(c) = lookup(&form) {
                return Ok(c);
            }
        }
        Err(Error::UnknownCategory {
            name: name.trim().to_string(),
            suggestion: suggest(&norm),
        })
    }
}

impl std::fmt::Display for Category {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Category {
    type Err = Error;
    fn from_str(s: &str) -> Result<Category> {
        Category::parse(s)
    }
}

/// Lower case, trimmed, runs of spaces/hyphens/underscores as one `_`.
fn normalise(name: &str) -> String {
    let mut out = String::with_capacity(name.len());
    for ch in name.trim().chars() {
        let ch = ch.to_ascii_lowercase();
        if ch == ' ' || ch == '-' || ch == '_' || ch == '\t' {
            if !out.is_empty() && !out.ends_with('_') {
                out.push('_');
            }
        } else {
            out.push(ch);
        }
    }
    while out.ends_with('_') {
        out.pop();
    }
    out
}

/// The name as given, then singular readings of its last word.
fn singular_forms(norm: &str) -> Vec<String> {
    let mut forms = vec![norm.to_string()];
    let mut push = |s: String| {
        if !s.is_empty() && !forms.contains(&s) {
            forms.push(s);
        }
    };
    if let Some(stem) = norm.strip_suffix("ies") {
        push(format!("{stem}y"));
    }
    if let Some(stem) = norm.strip_suffix("ves") {
        push(format!("{stem}fe"));
        push(format!("{stem}f"));
    }
    if let Some(stem) = norm.strip_suffix("es") {
        push(stem.to_string());
    }
    if let Some(stem) = norm.strip_suffix('s') {
        push(stem.to_string());
    }
    forms
}

fn lookup(norm: &str) -> Option<Category> {
    TABLE
        .iter()
        .find(|row| row.1 == norm)
        .map(|row| row.0)
        .or_else(|| ALIASES.iter().find(|(a, _)| *a == norm).map(|(_, c)| *c))
}

/// The nearest category name or alias by Damerau-Levenshtein distance (optimal
/// string alignment), if within `1 + len/4` edits (at most 3). Ties go to the
/// category names, then to table order.
fn suggest(norm: &str) -> Option<String> {
    if norm.is_empty() {
        return None;
    }
    let limit = (1 + norm.chars().count() / 4).min(3);
    let names = TABLE.iter().map(|r| r.1).chain(ALIASES.iter().map(|a| a.0));
    let mut best: Option<(usize, &str)> = None;
    for cand in names {
        let d = singular_forms(norm)
            .iter()
            .map(|f| edit_distance(f, cand))
            .min()
            .unwrap_or(usize::MAX);
        if d <= limit && best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, cand));
        }
    }
    best.map(|(_, name)| name.to_string())
}

/// Damerau-Levenshtein distance (optimal string alignment: insertions, deletions,
/// substitutions and adjacent transpositions each cost 1).
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let (n, m) = (a.len(), b.len());
    let mut d = vec![vec![0usize; m + 1]; n + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, v) in d[0].iter_mut().enumerate() {
        *v = j;
    }
    for i in 1..=n {
        for j in 1..=m {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut v = (d[i - 1][j] + 1)
                .min(d[i][j - 1] + 1)
                .min(d[i - 1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                v = v.min(d[i - 2][j - 2] + 1);
            }
            d[i][j] = v;
        }
    }
    d[n][m]
}

/// Category facts with user size overrides.
#[derive(Debug, Clone, PartialEq)]
pub struct Catalogue {
    sizes: [Vector3; 19],
    /// Per category: whether the user set its size.
    overridden: [bool; 19],
}

impl Default for Catalogue {
    /// The sizes of SPEC Appendix A.
    fn default() -> Self {
        Catalogue {
            sizes: Category::ALL.map(|c| c.info().size),
            overridden: [false; 19],
        }
    }
}

impl Catalogue {
    /// Default sizes overridden by a JSON file mapping names (categories or aliases)
    /// to `[w, d, h]` in metres, e.g. `{ "laptop": [0.36, 0.25, 0.02] }`.
    /// Errors name the file and the key: unknown names, sizes that are not three
    /// positive finite numbers, two keys meaning one category.
    pub fn from_file(path: &Path) -> Result<Catalogue> {
        let text = crate::input_file::read_text_file(path, crate::input_file::MAX_TEXT_BYTES)?;
        Catalogue::from_json(&text, path)
    }

    /// [`Catalogue::from_file`] on text already read; `path` names it in errors.
    pub fn from_json(text: &str, path: &Path) -> Result<Catalogue> {
        let value: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| Error::format(path, format!("not JSON: {e}")))?;
        let map = value.as_object().ok_or_else(|| {
            Error::format(
                path,
                "expected an object of sizes, like { \"laptop\": [0.36, 0.25, 0.02] }",
            )
        })?;
        let mut cat = Catalogue::default();
        let mut set_by: Vec<Option<&str>> = vec![None; 19];
        for (key, val) in map {
            let c = Category::parse(key)
                .map_err(|e| Error::content(path, format!("key '{key}': {e}")))?;
            if let Some(prev) = set_by[c.index()] {
                return Err(Error::content(
                    path,
                    format!("keys '{prev}' and '{key}' both set the size of {c}"),
                ));
            }
            set_by[c.index()] = Some(key);
            let nums: Option<Vec<f64>> = val
                .as_array()
                .map(|a| a.iter().map(|v| v.as_f64()).collect::<Option<Vec<_>>>())
                .unwrap_or(None);
            let size = nums
                .filter(|v| v.len() == 3)
                .and_then(|v| checked_size(v[0] as f32, v[1] as f32, v[2] as f32))
                .ok_or_else(|| {
                    Error::content(
                        path,
                        format!("key '{key}': expected [w, d, h], three positive numbers in metres, got {val}"),
                    )
                })?;
            cat.sizes[c.index()] = size;
            cat.overridden[c.index()] = true;
        }
        Ok(cat)
    }

    /// Box size (w, d, h) of `category`, metres.
    pub fn size(&self, category: Category) -> Vector3 {
        self.sizes[category.index()]
    }

    /// Sets the size of `category`; it must be three positive finite numbers below 10 m.
    pub fn set_size(&mut self, category: Category, size: Vector3) -> Result<()> {
        let s = checked_size(size.x, size.y, size.z).ok_or_else(|| {
            Error::invalid(
                "object size",
                format!("{category}: {size:?} is not three positive sizes in metres"),
            )
        })?;
        self.sizes[category.index()] = s;
        self.overridden[category.index()] = true;
        Ok(())
    }

    /// The category's facts with this catalogue's size.
    pub fn info(&self, category: Category) -> CategoryInfo {
        CategoryInfo {
            size: self.size(category),
            ..category.info()
        }
    }

    /// Size of a request: its own override, else the catalogue's when the user set
    /// it, else the typical size of the name it was asked by, else the default.
    pub fn size_of(&self, request: &ObjectRequest) -> Vector3 {
        let c = request.category;
        request
            .size
            .or(request.typical.filter(|_| !self.overridden[c.index()]))
            .unwrap_or_else(|| self.size(c))
    }
}

/// Three positive finite sizes, each at most 10 m.
fn checked_size(w: f32, d: f32, h: f32) -> Option<Vector3> {
    let ok = |v: f32| v.is_finite() && v > 0.0 && v <= 10.0;
    (ok(w) && ok(d) && ok(h)).then(|| Vector3::new(w, d, h))
}

/// One line of an object list: a category, how many, and an optional size.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectRequest {
    /// The category.
    pub category: Category,
    /// Instances wanted (>= 1).
    pub count: usize,
    /// Box size override (w, d, h), metres.
    pub size: Option<Vector3>,
    /// The typical size of the thing the request named, when its name is an alias
    /// with one ([`TYPICAL_SIZES`]: a mug, not the category's plate-sized box), used
    /// when neither `size` nor the catalogue (`--sizes`) overrides the category's.
    pub typical: Option<Vector3>,
    /// The alias it was asked by, when not the category's own name ([`alias_name`]:
    /// `mug` for dishware), shown in outputs in place of the category's name.
    pub name: Option<String>,
}

/// Default boxes (w, d, h, metres) of aliases that name one kind of thing much smaller
/// or larger than their category's default (SPEC Appendix A gives dishware one 0.25 x
/// 0.25 x 0.04 box for plates, bowls and mugs alike). This project's addition.
pub const TYPICAL_SIZES: &[(&str, [f32; 3])] = &[
    ("mug", [0.12, 0.09, 0.10]),
    ("coffee_mug", [0.12, 0.09, 0.10]),
    ("cup", [0.09, 0.09, 0.09]),
    ("teacup", [0.11, 0.09, 0.07]),
    ("glass", [0.08, 0.08, 0.12]),
    ("tumbler", [0.08, 0.08, 0.10]),
    ("bowl", [0.16, 0.16, 0.07]),
];

/// The alias `name` reads as (normalised, singular, as [`Category::parse`] reads it),
/// when it names its category by another word: `Mugs` gives `mug`; a category's own
/// name (`book`, `books`) or an unknown name gives `None`.
pub fn alias_name(name: &str) -> Option<String> {
    let norm = normalise(name);
    for form in singular_forms(&norm) {
        if TABLE.iter().any(|row| row.1 == form) {
            return None;
        }
        if ALIASES.iter().any(|(a, _)| *a == form) {
            return Some(form);
        }
    }
    None
}

/// Per requested instance, in request order: the name to show it by (its alias, else
/// its category's), numbered from 1 (`mug 2`) when that name has more than one
/// instance.
pub fn instance_labels(request: &[ObjectRequest]) -> Vec<String> {
    let shown = |r: &ObjectRequest| {
        r.name
            .clone()
            .unwrap_or_else(|| r.category.name().to_string())
    };
    numbered_labels(
        request
            .iter()
            .flat_map(|r| std::iter::repeat_n(shown(r), r.count))
            .collect(),
    )
}

/// `names` with each name that occurs more than once numbered from 1 in order
/// (`mug 1`, `mug 2`), the others as they are.
pub fn numbered_labels(names: Vec<String>) -> Vec<String> {
    names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            if names.iter().filter(|m| *m == n).count() > 1 {
                format!("{n} {}", names[..=i].iter().filter(|m| *m == n).count())
            } else {
                n.clone()
            }
        })
        .collect()
}

/// The typical size of `name` (an alias of [`TYPICAL_SIZES`], plurals read as with
/// [`Category::parse`]), if it has one.
pub fn typical_size(name: &str) -> Option<Vector3> {
    let norm = normalise(name);
    singular_forms(&norm).iter().find_map(|f| {
        TYPICAL_SIZES
            .iter()
            .find(|(a, _)| a == f)
            .map(|(_, s)| Vector3::new(s[0], s[1], s[2]))
    })
}

/// Requests of one category, size, typical size and name merged into one, counts added,
/// in first-seen order.
pub fn merge_requests(parsed: Vec<ObjectRequest>) -> Vec<ObjectRequest> {
    let mut out: Vec<ObjectRequest> = Vec::new();
    for req in parsed {
        match out.iter_mut().find(|o| {
            o.category == req.category
                && o.size == req.size
                && o.typical == req.typical
                && o.name == req.name
        }) {
            Some(o) => o.count += req.count,
            None => out.push(req),
        }
    }
    out
}

/// Most instances of one category in a request.
pub const MAX_COUNT: usize = 1000;

/// Parses the command-line form `laptop,mouse,book:3`: comma-separated names
/// (categories or aliases), each with an optional `:count` (1-1000). Whitespace
/// around items is ignored; empty items are an error.
pub fn parse_object_list(list: &str) -> Result<Vec<ObjectRequest>> {
    if list.trim().is_empty() {
        return Err(Error::invalid("objects", "the object list is empty"));
    }
    let mut out = Vec::new();
    for (k, item) in list.split(',').enumerate() {
        let item = item.trim();
        if item.is_empty() {
            return Err(Error::invalid(
                "objects",
                format!("item {} of '{list}' is empty", k + 1),
            ));
        }
        let (name, count) = match item.rsplit_once(':') {
            Some((n, c)) => (n.trim(), parse_count(c.trim()).ok_or_else(|| {
                Error::invalid(
                    "objects",
                    format!("'{item}': the count after ':' must be a whole number from 1 to {MAX_COUNT}"),
                )
            })?),
            None => (item, 1),
        };
        let category = Category::parse(name)?;
        out.push(ObjectRequest {
            category,
            count,
            size: None,
            typical: typical_size(name),
            name: alias_name(name),
        });
    }
    Ok(out)
}

fn parse_count(s: &str) -> Option<usize> {
    s.parse::<usize>()
        .ok()
        .filter(|&c| (1..=MAX_COUNT).contains(&c))
}

/// Reads an object file: one object per line, `category [count] [w d h]` (metres),
/// `#` starts a comment, blank lines are skipped. Names may contain spaces
/// (`remote control 2`). Errors name the file and the line.
pub fn parse_object_file(path: &Path) -> Result<Vec<ObjectRequest>> {
    // A regular file of at most 64 MiB: `@/dev/zero` or a FIFO is refused unopened.
    let text = crate::input_file::read_text_file(path, crate::input_file::MAX_TEXT_BYTES)?;
    parse_object_text(&text, path)
}

/// [`parse_object_file`] on text already read; `path` names it in errors.
pub fn parse_object_text(text: &str, path: &Path) -> Result<Vec<ObjectRequest>> {
    let mut out = Vec::new();
    for (n, raw) in text.lines().enumerate() {
        let line_no = n + 1;
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let err = |msg: String| Error::format(path, format!("line {line_no}: {msg}"));
        let words: Vec<&str> = line.split_whitespace().collect();
        // The name is the leading run of words that are not numbers.
        let split = words
            .iter()
            .position(|w| w.parse::<f64>().is_ok())
            .unwrap_or(words.len());
        if split == 0 {
            return Err(err(format!("'{line}' does not start with an object name")));
        }
        let name = words[..split].join(" ");
        let category = Category::parse(&name).map_err(|e| err(e.to_string()))?;
        let nums = &words[split..];
        let (count, size) = match nums.len() {
            0 => (1, None),
            1 => (
                parse_count(nums[0]).ok_or_else(|| bad_count(&err, nums[0]))?,
                None,
            ),
            3 => (1, Some(parse_size(nums, &err)?)),
            4 => (
                parse_count(nums[0]).ok_or_else(|| bad_count(&err, nums[0]))?,
                Some(parse_size(&nums[1..], &err)?),
            ),
            k => {
                return Err(err(format!(
                    "expected 'category [count] [w d h]', got {k} numbers after '{name}'"
                )))
            }
        };
        out.push(ObjectRequest {
            category,
            count,
            size,
            typical: typical_size(&name),
            name: alias_name(&name),
        });
    }
    if out.is_empty() {
        return Err(Error::content(path, "no objects listed"));
    }
    Ok(out)
}

fn bad_count(err: &impl Fn(String) -> Error, s: &str) -> Error {
    err(format!(
        "count '{s}' must be a whole number from 1 to {MAX_COUNT}"
    ))
}

fn parse_size(nums: &[&str], err: &impl Fn(String) -> Error) -> Result<Vector3> {
    let v: Vec<f32> = nums.iter().filter_map(|s| s.parse::<f32>().ok()).collect();
    if v.len() == 3 {
        if let Some(s) = checked_size(v[0], v[1], v[2]) {
            return Ok(s);
        }
    }
    Err(err(format!(
        "size '{}' must be three positive numbers in metres (at most 10)",
        nums.join(" ")
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mug_is_mug_sized_unless_the_user_says_otherwise() {
        let reqs = parse_object_list("Mugs:2,plate,dishware,bowl").unwrap();
        let cat = Catalogue::default();
        let sizes: Vec<Vector3> = reqs.iter().map(|r| cat.size_of(r)).collect();
        assert_eq!(sizes[0], Vector3::new(0.12, 0.09, 0.10));
        // A plate and the category itself keep SPEC's dishware box.
        assert_eq!(sizes[1], Vector3::new(0.25, 0.25, 0.04));
        assert_eq!(sizes[2], Vector3::new(0.25, 0.25, 0.04));
        assert_eq!(sizes[3], Vector3::new(0.16, 0.16, 0.07));
        // --sizes for the category wins over the typical size; a request's own wins.
        let mut set = Catalogue::default();
        set.set_size(Category::Dishware, Vector3::new(0.3, 0.3, 0.05))
            .unwrap();
        assert_eq!(set.size_of(&reqs[0]), Vector3::new(0.3, 0.3, 0.05));
        let own = parse_object_text("mug 0.1 0.1 0.1\n", Path::new("o.txt")).unwrap();
        assert_eq!(set.size_of(&own[0]), Vector3::new(0.1, 0.1, 0.1));
        // Merged only with the same typical size: mugs and plates stay apart.
        let merged = merge_requests(parse_object_list("mug,plate,cup,mug").unwrap());
        assert_eq!(
            merged.iter().map(|r| r.count).collect::<Vec<_>>(),
            vec![2, 1, 1]
        );
    }

    #[test]
    fn table_is_in_enum_order_and_names_round_trip() {
        for (i, c) in Category::ALL.iter().enumerate() {
            assert_eq!(c.index(), i);
            assert_eq!(TABLE[i].0, *c);
            assert_eq!(Category::parse(c.name()).unwrap(), *c);
            // serde agrees with name()
            assert_eq!(
                serde_json::to_string(c).unwrap(),
                format!("\"{}\"", c.name())
            );
        }
    }

    #[test]
    fn aliases_are_unique_and_never_shadow_a_category() {
        let mut seen = std::collections::BTreeSet::new();
        for (a, _) in ALIASES {
            assert!(seen.insert(*a), "duplicate alias {a}");
            assert!(
                TABLE.iter().all(|r| r.1 != *a),
                "alias {a} is a category name"
            );
            assert_eq!(normalise(a), *a, "alias {a} not normalised");
        }
    }

    #[test]
    fn edit_distance_counts_transpositions_once() {
        assert_eq!(edit_distance("labtop", "laptop"), 1);
        assert_eq!(edit_distance("lpatop", "laptop"), 1);
        assert_eq!(edit_distance("", "pen"), 3);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
    }

    #[test]
    fn aliases_keep_the_name_they_were_asked_by() {
        assert_eq!(alias_name("Mugs").as_deref(), Some("mug"));
        assert_eq!(alias_name("coffee mug").as_deref(), Some("coffee_mug"));
        assert_eq!(alias_name("books"), None);
        assert_eq!(alias_name("dishware"), None);
        assert_eq!(alias_name("no_such_thing"), None);
        let r = parse_object_list("mug:2,plate,book,notebook").unwrap();
        let names: Vec<Option<&str>> = r.iter().map(|q| q.name.as_deref()).collect();
        assert_eq!(names, [Some("mug"), Some("plate"), None, Some("notebook")]);
        assert_eq!(
            instance_labels(&r),
            ["mug 1", "mug 2", "plate", "book", "notebook"]
        );
        // Mugs and plates stay apart when merged; two mug requests merge.
        let m = merge_requests(parse_object_list("mug,plate,mug").unwrap());
        assert_eq!(m.len(), 2);
        assert_eq!((m[0].name.as_deref(), m[0].count), (Some("mug"), 2));
    }

    #[test]
    fn normalisation() {
        assert_eq!(normalise("  Desk - Light "), "desk_light");
        assert_eq!(normalise("TV__remote"), "tv_remote");
    }
}
