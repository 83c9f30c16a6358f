//! The dashboard's layouts (`analyze --layout`) and its blueprint: one view
//! per trace and kind, side by side, in tabbed groups placed by the layout's
//! table.

use super::*;

/// The traces in the order the views show them: the measurement first, then its baseline, then the model.
pub(super) fn shown<'a, 'b>(traces: &'a [MeasuredTrace<'b>]) -> Vec<&'a MeasuredTrace<'b>> {
    let rank = |k: &str| match k {
        "measured" => 0,
        "baseline" => 1,
        _ => 2,
    };
    let mut v: Vec<_> = traces.iter().collect();
    v.sort_by_key(|t| rank(&t.key));
    v
}

/// The stacked views of the dashboard, by tab group: (tab, entity kind, view
/// title with `{}` for the trace's label and `{db}` for the level scale, a
/// time series or a spectrum).
#[rustfmt::skip]
const STACKS: [&[(&str, &str, &str, bool)]; 4] = [
    &[
        ("Signal as read", "signal/raw", "{} [{unit} vs time]", true),
        ("Time-synchronous average", "signal/tsa", "TSA, {} (one revolution)", true),
        ("Residual", "signal/residual", "Residual, {} (TSA without shaft orders 0–2 and mesh harmonics)", true),
        ("Difference", "signal/difference", "Difference, {} (residual without the first sidebands)", true),
    ],
    &[
        ("Order spectra", "spectrum/order", "Order spectrum, {} [shaft-1 orders; {db}] white: mesh harmonics, yellow: sidebands, cyan: stages", false),
        ("Spectra", "spectrum/frequency", "Spectrum, {} [Hz; {db}] white: mesh harmonics, yellow: sidebands, cyan: stages", false),
    ],
    &[
        ("Envelope spectra", "spectrum/envelope", "Envelope spectrum of the band f_m ± 3.5 f_r, {} [Hz] cyan: shaft rates", false),
        ("Cepstra", "spectrum/cepstrum", "Cepstrum, {} [quefrency ms]", false),
    ],
    &[
        ("NA4", "indicators/na4", "NA4 per revolution, {} (running baseline)", true),
        ("Kurtosis", "indicators/kurtosis", "Kurtosis per revolution, {}", true),
        ("RMS", "indicators/rms", "RMS per revolution, {} [{unit}]", true),
    ],
];

/// The dashboard's layouts (`analyze --layout`), each for one question.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MeasuredLayout {
    /// Everything at a glance: signals and envelope/cepstrum/spectrogram
    /// on top, the spectra across the middle, the indicators and the notes below.
    #[default]
    Dashboard,
    /// Is there a fault, and on which shaft: the spectra large across the
    /// top, envelope spectra, cepstra and spectrograms below.
    Spectra,
    /// How it develops: the indicators per revolution large across the top.
    Trend,
}

/// A group of views: each holds one view per trace, side by side, and, but
/// for the notes, tabs (`STACKS`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Group {
    Signals,
    Spectra,
    Other,
    Indicators,
    Notes,
}

/// A layout: rows (height share) of cells (group, width share).
type LayoutTable = [(f64, &'static [(Group, f64)]); 3];

#[rustfmt::skip]
const DASHBOARD: LayoutTable = [
    (0.36, &[(Group::Signals, 0.5), (Group::Other, 0.5)]),
    (0.34, &[(Group::Spectra, 1.0)]),
    (0.30, &[(Group::Indicators, 0.55), (Group::Notes, 0.45)]),
];
#[rustfmt::skip]
const SPECTRA: LayoutTable = [
    (0.46, &[(Group::Spectra, 1.0)]),
    (0.30, &[(Group::Other, 0.62), (Group::Signals, 0.38)]),
    (0.24, &[(Group::Indicators, 0.55), (Group::Notes, 0.45)]),
];
#[rustfmt::skip]
const TREND: LayoutTable = [
    (0.40, &[(Group::Indicators, 1.0)]),
    (0.30, &[(Group::Signals, 0.5), (Group::Other, 0.5)]),
    (0.30, &[(Group::Spectra, 0.62), (Group::Notes, 0.38)]),
];

impl MeasuredLayout {
    pub(super) fn table(self) -> &'static LayoutTable {
        match self {
            MeasuredLayout::Dashboard => &DASHBOARD,
            MeasuredLayout::Spectra => &SPECTRA,
            MeasuredLayout::Trend => &TREND,
        }
    }

    /// The (width, height) shares of `group`'s cell.
    pub(super) fn share(self, group: Group) -> (f64, f64) {
        self.table()
            .iter()
            .find_map(|(r, row)| row.iter().find(|(g, _)| *g == group).map(|(_, c)| (*c, *r)))
            .unwrap_or((0.5, 0.3))
    }
}

pub(super) fn blueprint(
    all: &[MeasuredTrace],
    show: Option<&str>,
    layout: MeasuredLayout,
) -> Result<(Blueprint, Board)> {
    let traces = shown(all);
    let mut board = Board::focused(show);
    let dbn = format!("dB re its strongest line, {DB_RANGE:.0} dB shown");
    let n = traces.len().max(1) as f64;
    // One view per trace and kind (units differ: a measurement in its own
    // units, the model in m/s²), side by side, each the full height of its
    // row (stacked, three traces left 60–70 px a view: no axis readable);
    // each group says whether it holds the `--show` view.
    let mut stack = |&(name, kind, title, series): &(&str, &str, &str, bool)| {
        let mut focused = false;
        let views: Vec<ContainerLike> = traces
            .iter()
            .map(|t| {
                let title = title
                    .replace("{}", &t.label)
                    .replace("{db}", &dbn)
                    .replace("{unit}", &t.unit);
                focused |= board.is_focus(&title);
                let origin = format!("/{kind}/{}", t.key);
                if series {
                    // The indicators per revolution: a value range without
                    // the start-up revolutions, whose transient would
                    // flatten the trend (NA4 reaches 10⁴ there).
                    let two_series = kind == "indicators/na4"
                        && t.key == "measured"
                        && traces.iter().any(|b| b.key == "baseline");
                    let mut props = indicator_props(kind, t, &traces, layout, n);
                    // One series a view, named by the title: no legend over
                    // the signal (the NA4 view with the baseline carried has two).
                    if !two_series {
                        props.retain(|(name, _)| name != "PlotLegend");
                        props.push(prop(&PlotLegend::new().with_visible(false)));
                    }
                    board.view(
                        &title,
                        TimeSeriesView::new(title.clone()).with_origin(origin),
                        props,
                    )
                } else {
                    // A spectrum: a line plot with its axes (the same as a
                    // simulation's spectra), its bounds stored in the blueprint.
                    let props = Spec::of(kind)
                        .map(|sp| vec![prop(&sp.axes(t, traces.len(), layout).bounds())])
                        .unwrap_or_default();
                    board.view(
                        &title,
                        Spatial2DView::new(title.clone()).with_origin(origin),
                        props,
                    )
                }
            })
            .collect();
        (
            ContainerLike::from(Horizontal::new(views).with_name(name)),
            focused,
        )
    };
    let [signals, spectra, other, indicators] =
        STACKS.map(|group| group.iter().map(&mut stack).collect::<Vec<_>>());
    let spectrograms: Vec<ContainerLike> = traces
        .iter()
        .map(|t| {
            Spatial2DView::new(format!(
                "Spectrogram, {} (time →, frequency ↑ to 3.5 mesh; {DB_RANGE:.0} dB)",
                t.label
            ))
            .with_origin(format!("/spectrogram/{}", t.key))
            .into()
        })
        .collect();
    let mut other = other;
    other.push((
        Horizontal::new(spectrograms)
            .with_name("Spectrograms")
            .into(),
        false,
    ));
    // Each group's tabs open on the stack holding the `--show` view.
    let tabs = |group: Vec<(ContainerLike, bool)>| {
        let first = group.iter().position(|(_, f)| *f).unwrap_or(0);
        board.tabs_opening(group.into_iter().map(|(c, _)| c).collect(), first)
    };
    let [signals, spectra, other, indicators] = [signals, spectra, other, indicators].map(tabs);
    if !board.focus_found() {
        return Err(crate::viz::UnknownView {
            asked: show.unwrap_or_default().to_string(),
            views: board.names().collect::<Vec<_>>().join("; "),
        }
        .into());
    }
    // Each group once, where its layout puts it.
    let mut groups = [
        Some(signals),
        Some(spectra),
        Some(other),
        Some(indicators),
        Some(TextDocumentView::new("Notes").with_origin("/notes").into()),
    ];
    let mut cell = |g: Group| -> ContainerLike {
        let i = match g {
            Group::Signals => 0,
            Group::Spectra => 1,
            Group::Other => 2,
            Group::Indicators => 3,
            Group::Notes => 4,
        };
        groups[i]
            .take()
            .unwrap_or_else(|| Vertical::new(Vec::<ContainerLike>::new()).into())
    };
    let table = layout.table();
    let rows: Vec<ContainerLike> = table
        .iter()
        .map(|(_, row)| {
            Horizontal::new(row.iter().map(|(g, _)| cell(*g)).collect::<Vec<_>>())
                .with_column_shares(row.iter().map(|(_, c)| *c as f32).collect::<Vec<_>>())
                .into()
        })
        .collect();
    let bp = dashboard_blueprint(
        Vertical::new(rows)
            .with_row_shares(table.iter().map(|(r, _)| *r as f32).collect::<Vec<_>>()),
    );
    Ok((bp, board))
}

/// The properties of a per-revolution indicator's view: a value range
/// without the start-up revolutions, whose transient would flatten the
/// trend (NA4 reaches 10⁴ there); none for another kind of view.
fn indicator_props(
    kind: &str,
    t: &MeasuredTrace,
    traces: &[&MeasuredTrace],
    layout: MeasuredLayout,
    n: f64,
) -> Vec<board::Property> {
    let Some(get) = indicator_of(kind) else {
        return Vec::new();
    };
    let skip = startup_revolutions(t.m.per_revolution.len());
    let mut v: Vec<f64> = t.m.per_revolution.iter().skip(skip).map(get).collect();
    // The measured NA4 with the baseline carried over shares its view.
    if kind == "indicators/na4"
        && t.key == "measured"
        && let Some(b) = traces.iter().find(|b| b.key == "baseline")
    {
        v.extend(
            crate::measured::na4_carried(b.m, t.m)
                .into_iter()
                .skip(skip),
        );
    }
    let (c, r) = layout.share(Group::Indicators);
    let (_, h) = crate::viz::views::area_px(c / n, r);
    crate::viz::views::series_props(
        None,
        Some(crate::viz::views::legible_range(
            std::iter::once(v.as_slice()),
            h - 22.0,
            2,
        )),
    )
}

/// Revolutions a value range of the per-revolution indicators leaves out:
/// the first tenth of the record, at least one (NA4's running baseline of
/// the first few revolutions is a handful of samples: its NA4 reaches 10⁴).
fn startup_revolutions(n: usize) -> usize {
    (n / 10).max(1).min(n.saturating_sub(1))
}

/// The per-revolution figure an indicator stack shows.
fn indicator_of(kind: &str) -> Option<fn(&crate::measured::RevolutionFigures) -> f64> {
    match kind {
        "indicators/na4" => Some(|r| r.na4),
        "indicators/kurtosis" => Some(|r| r.kurtosis),
        "indicators/rms" => Some(|r| r.rms),
        _ => None,
    }
}
