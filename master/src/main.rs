//! `railcosim`: load any FMI 2.0 Co-Simulation FMU, run one, couple several from an SSP file.

use std::io::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{anyhow, Context as _, Result};
use clap::{Parser, Subcommand, ValueEnum};

use master::engine::autostep::{
    check_capable, AutoStep, DEFAULT_MAX_STEP_WITH_DERIVATIVES, DEFAULT_MIN_STEP,
    DEFAULT_TOLERANCE, DEFAULT_TOLERANCE_WITH_DERIVATIVES,
};
use master::engine::{Engine, Order, Setup};
use master::fmu::Fmu;
use master::input::InputTable;
use master::railway::RailwaySummary;
use master::strategy::{ForceDirection, Strategy, StrategyOptions};
use master::study::{Directions, StudyOptions};
use master::system::{prepare, simulate_columns, RunOptions};
use master::value::{check_settable, parse_value, split_assignment};

#[derive(Parser)]
#[command(
    name = "railcosim",
    version,
    about = "Load FMI 2.0 Co-Simulation FMUs, run one, couple several from an SSP system"
)]
struct Cli {
    /// Log level of the master and of the FMUs' messages: error, warn, info, debug, trace.
    #[arg(long, global = true, default_value = "info", value_parser = parse_level)]
    log_level: log::LevelFilter,
    /// Switch the FMUs' debug logging on (fmi2Instantiate loggingOn = true, all categories).
    #[arg(long, global = true)]
    debug_logging: bool,
    /// No progress bar even on a terminal.
    #[arg(long, global = true)]
    no_progress: bool,
    #[command(subcommand)]
    command: Command,
}

fn parse_level(s: &str) -> Result<log::LevelFilter, String> {
    s.parse()
        .map_err(|_| format!("{s:?} is none of off, error, warn, info, debug, trace"))
}

/// `--step H` (s) or `--step auto`.
#[derive(Clone, Copy)]
enum StepArg {
    Fixed(f64),
    Auto,
}

fn parse_step(s: &str) -> Result<StepArg, String> {
    if s == "auto" {
        return Ok(StepArg::Auto);
    }
    s.parse()
        .map(StepArg::Fixed)
        .map_err(|_| format!("{s:?} is neither a number of seconds nor auto"))
}

/// The error control's options of `run` and `strategy`.
#[derive(clap::Args)]
struct AutoArgs {
    /// With --step auto: the largest accepted coupling-error estimate (the largest change of a
    /// coupling input over a step, in units of its nominal; docs/master.md; default 1e-4, with
    /// --input-derivatives 3e-4: the first-order predictor's error then).
    #[arg(long, allow_negative_numbers = true)]
    tolerance: Option<f64>,
    /// With --step auto: the smallest communication step, s (default 1e-6).
    #[arg(long, allow_negative_numbers = true)]
    min_step: Option<f64>,
    /// With --step auto: the largest communication step, s (default: the output interval; with
    /// --input-derivatives 2 ms, or the output interval if shorter).
    #[arg(long, allow_negative_numbers = true)]
    max_step: Option<f64>,
    /// With --step auto: every step a whole multiple of this, s (default: any length); the
    /// output interval must be a multiple of it. Set it to the FMUs' internal step limit
    /// (solver.max_step) to keep their sub-steps the same whatever the step (docs/master.md).
    #[arg(long, allow_negative_numbers = true)]
    step_quantum: Option<f64>,
    /// First-order input interpolation (fixed and auto step): FMUs that declare
    /// canInterpolateInputs get each continuous input's derivative (fmi2SetRealInputDerivatives):
    /// the slope to the source's value at t + h when the source steps first (Gauss-Seidel),
    /// else the last step's slope; others hold their inputs as without it (docs/master.md).
    #[arg(long)]
    input_derivatives: bool,
}

impl AutoArgs {
    /// The error control for `step`, or `None` for a fixed step (then none of the options may
    /// be given).
    fn control(&self, step: StepArg) -> Result<Option<AutoStep>> {
        match step {
            StepArg::Auto => Ok(Some(AutoStep {
                min_step: self.min_step.unwrap_or(DEFAULT_MIN_STEP),
                max_step: self.max_step,
                // Only where no --max-step is given (AutoStep::check).
                default_max_step: self
                    .input_derivatives
                    .then_some(DEFAULT_MAX_STEP_WITH_DERIVATIVES),
                quantum: self.step_quantum,
                ..AutoStep::new(self.tolerance.unwrap_or(if self.input_derivatives {
                    DEFAULT_TOLERANCE_WITH_DERIVATIVES
                } else {
                    DEFAULT_TOLERANCE
                }))
            })),
            StepArg::Fixed(_) => {
                for (given, flag) in [
                    (self.tolerance.is_some(), "--tolerance"),
                    (self.min_step.is_some(), "--min-step"),
                    (self.max_step.is_some(), "--max-step"),
                    (self.step_quantum.is_some(), "--step-quantum"),
                ] {
                    if given {
                        anyhow::bail!("{flag} applies to --step auto only");
                    }
                }
                Ok(None)
            }
        }
    }
}

/// The output grid of `--step auto` where no --output-interval is given, s.
const AUTO_OUTPUT_INTERVAL: f64 = 0.01;

#[derive(Clone, Copy, ValueEnum)]
enum OrderArg {
    GaussSeidel,
    Jacobi,
}

#[derive(Clone, Copy, ValueEnum)]
enum StrategyArg {
    A,
    B,
    C,
    D,
}

#[derive(Clone, Copy, ValueEnum)]
enum ForceDirectionArg {
    Tangential,
    #[value(name = "coupler_line")]
    CouplerLine,
}

/// `railcosim study --force-direction`.
#[derive(Clone, Copy, ValueEnum)]
enum StudyDirectionArg {
    Tangential,
    #[value(name = "coupler_line")]
    CouplerLine,
    /// a and d once per direction.
    Both,
}

#[derive(Subcommand)]
enum Command {
    /// Model name, FMI version, capabilities, default experiment and every variable of an FMU.
    Info { fmu: PathBuf },
    /// Run one FMU at a fixed communication step.
    Simulate {
        fmu: PathBuf,
        /// Stop time, s.
        #[arg(long, allow_negative_numbers = true)]
        stop: f64,
        /// Communication step, s.
        #[arg(long, allow_negative_numbers = true)]
        step: f64,
        /// NAME=VALUE, typed by the variable (Boolean true/false/1/0, Enumeration item name or value).
        #[arg(long = "start", value_name = "NAME=VALUE")]
        starts: Vec<String>,
        /// CSV of input time series: first column time (s), then one column per input name.
        #[arg(long)]
        input: Option<PathBuf>,
        /// Output interval, s: an integer multiple of the step (default: the step).
        #[arg(long, allow_negative_numbers = true)]
        output_interval: Option<f64>,
        /// Comma-separated variables to write (default: every output).
        #[arg(long, value_delimiter = ',')]
        outputs: Option<Vec<String>>,
        /// Result CSV.
        #[arg(long)]
        out: PathBuf,
        /// Also write a run summary JSON here.
        #[arg(long)]
        summary: Option<PathBuf>,
    },
    /// Run FMUs coupled by an SSP 1.0 system (.ssd file or .ssp archive).
    Run {
        system: PathBuf,
        /// Stop time, s.
        #[arg(long, allow_negative_numbers = true)]
        stop: f64,
        /// Communication step, s, or `auto` (error-controlled, with rollback).
        #[arg(long, allow_negative_numbers = true, value_parser = parse_step)]
        step: StepArg,
        #[command(flatten)]
        auto: AutoArgs,
        /// Output folder: results.csv and summary.json.
        #[arg(long)]
        out: PathBuf,
        #[arg(long, value_enum, default_value = "gauss-seidel")]
        order: OrderArg,
        /// COMPONENT.NAME=VALUE.
        #[arg(long = "start", value_name = "COMPONENT.NAME=VALUE")]
        starts: Vec<String>,
        /// Output interval, s: an integer multiple of the step (default: the multiple nearest 0.01 s, at least the step).
        #[arg(long, allow_negative_numbers = true)]
        output_interval: Option<f64>,
        /// Comma-separated COMPONENT.NAME to write (default: every output and connected input).
        #[arg(long, value_delimiter = ',')]
        outputs: Option<Vec<String>>,
        /// Label for the summary's `strategy` (default: the system's name).
        #[arg(long)]
        strategy: Option<String>,
    },
    /// Run one of the four strategies (docs/design.md) on the reference scenario:
    /// a = TrainLTD, then WagonGroup from its recorded boundary; b, c = WagonGroup with the rest
    /// of the train inside (single_dof, big_masses); d = the co-simulation strategy_d.ssd.
    Strategy {
        #[arg(value_enum)]
        strategy: StrategyArg,
        /// Output folder: results.csv and summary.json.
        #[arg(long)]
        out: PathBuf,
        /// Stop time, s.
        #[arg(long, allow_negative_numbers = true, default_value_t = 260.0)]
        stop: f64,
        /// Communication step, s, or `auto` (d only: error-controlled, with rollback).
        #[arg(long, allow_negative_numbers = true, default_value = "0.001", value_parser = parse_step)]
        step: StepArg,
        #[command(flatten)]
        auto: AutoArgs,
        /// WagonGroup's boundary.force_direction.
        #[arg(long, value_enum, default_value = "tangential")]
        force_direction: ForceDirectionArg,
        /// Ordering of the two FMUs of d (Jacobi: one thread per FMU).
        #[arg(long, value_enum, default_value = "gauss-seidel")]
        order: OrderArg,
        /// Folder with TrainLTD.fmu and WagonGroup.fmu (and strategy_d.ssp, used by d if present).
        #[arg(long, default_value = "target/fmu")]
        fmu_dir: PathBuf,
    },
    /// The seed study's comparison: the chosen strategies on the reference scenario (a, b, c
    /// at 1 ms, d at each step), one folder per run, summary.json, report.md and the plots.
    Study {
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Stop time of every run, s.
        #[arg(long, allow_negative_numbers = true, default_value_t = 260.0)]
        stop: f64,
        /// Comma-separated strategies, run in this order.
        #[arg(long, value_enum, value_delimiter = ',', default_value = "a,b,c,d")]
        strategies: Vec<StrategyArg>,
        /// Comma-separated communication steps of strategy d, s [default: 1e-3,1e-4,2.5e-5].
        #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
        steps: Option<Vec<f64>>,
        /// WagonGroup's boundary.force_direction for a and d (both: each once per direction)
        /// [default: tangential].
        #[arg(long, value_enum)]
        force_direction: Option<StudyDirectionArg>,
        /// Folder with TrainLTD.fmu and WagonGroup.fmu (and strategy_d.ssp, used by d if present).
        #[arg(long, default_value = "target/fmu")]
        fmu_dir: PathBuf,
    },
}

impl From<StrategyArg> for Strategy {
    fn from(s: StrategyArg) -> Strategy {
        match s {
            StrategyArg::A => Strategy::A,
            StrategyArg::B => Strategy::B,
            StrategyArg::C => Strategy::C,
            StrategyArg::D => Strategy::D,
        }
    }
}

/// Routes the master's and the FMUs' log records to stderr. FMU records come from fmi-sys's C
/// logger shim with the instance name as target and module path "logger".
struct StderrLog {
    level: log::LevelFilter,
}

impl log::Log for StderrLog {
    fn enabled(&self, m: &log::Metadata<'_>) -> bool {
        m.level() <= self.level
    }
    fn log(&self, r: &log::Record<'_>) {
        if !self.enabled(r.metadata()) {
            return;
        }
        let level = match r.level() {
            log::Level::Error => "error",
            log::Level::Warn => "warning",
            log::Level::Info => "info",
            log::Level::Debug => "debug",
            log::Level::Trace => "trace",
        };
        let mut err = std::io::stderr().lock();
        let _ = if r.module_path() == Some("logger") {
            writeln!(err, "[{}] {level}: {}", r.target(), r.args())
        } else {
            writeln!(err, "railcosim: {level}: {}", r.args())
        };
    }
    fn flush(&self) {}
}

/// Four significant digits.
fn sig(x: f64) -> String {
    if x == 0.0 || (1e-3..1e6).contains(&x.abs()) {
        format!(
            "{:.*}",
            (3 - x.abs().log10().floor().max(-3.0) as i32).clamp(0, 6) as usize,
            x
        )
    } else {
        format!("{x:.3e}")
    }
}

/// The error control's counts, after a `--step auto` run.
fn log_auto(s: &master::output::Summary) {
    if let Some(a) = &s.autostep {
        log::info!(
            "--step auto (tolerance {}{}): {} steps accepted, {} rejected ({} before every FMU had stepped){}; steps {} .. {} s; error estimate peak {}",
            master::output::num(a.tolerance),
            a.quantum
                .map(|q| format!(", quantum {} s", master::output::num(q)))
                .unwrap_or_default(),
            a.accepted,
            a.rejected,
            a.rejected_early,
            if a.forced > 0 {
                format!(", {} forced at --min-step", a.forced)
            } else {
                String::new()
            },
            a.smallest_step.map(sig).unwrap_or_else(|| "-".into()),
            a.largest_step.map(sig).unwrap_or_else(|| "-".into()),
            sig(a.error_peak)
        );
    }
}

fn main() {
    let cli = Cli::parse();
    let logger: &'static StderrLog = Box::leak(Box::new(StderrLog {
        level: cli.log_level,
    }));
    if log::set_logger(logger).is_ok() {
        log::set_max_level(cli.log_level);
    }
    if let Err(e) = run(cli) {
        eprintln!("railcosim: error: {e:#}");
        std::process::exit(1);
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Info { fmu } => {
            let f = Fmu::open(&fmu)?;
            let text = master::info::report(&f.file_name, &f.description);
            match std::io::stdout().lock().write_all(text.as_bytes()) {
                // `railcosim info X | head` closes the pipe early: not an error.
                Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
                _ => Ok(()),
            }
        }
        Command::Simulate {
            fmu,
            stop,
            step,
            starts,
            input,
            output_interval,
            outputs,
            out,
            summary,
        } => {
            let loading_started = Instant::now();
            let f = Fmu::open(&fmu)?;
            let mut values = Vec::new();
            for s in &starts {
                let (name, text) = split_assignment(s).map_err(|e| anyhow!("--start {e}"))?;
                let v = f
                    .variable(name)
                    .map_err(|e| anyhow!("--start {s:?}: {e}"))?;
                check_settable(v, &f.file_name).map_err(|e| anyhow!("--start {s:?}: {e}"))?;
                values.push((
                    name.to_string(),
                    parse_value(&f.description, v, text)
                        .map_err(|e| anyhow!("--start {s:?}: {e}"))?,
                ));
            }
            let table = match &input {
                Some(p) => Some((0, InputTable::read(p).map_err(|e| anyhow!(e))?)),
                None => None,
            };
            let columns = simulate_columns(&f, outputs.as_deref())?;
            let name = f.description.model_name.clone();
            let setup = Setup {
                components: vec![master::engine::ComponentSpec {
                    name: name.clone(),
                    fmu: f,
                    starts: values,
                }],
                links: vec![],
                table,
                columns,
                prefix_columns: false,
                order: Order::GaussSeidel,
                start: 0.0,
                stop,
                step,
                output_interval: output_interval.unwrap_or(step),
                debug_logging: cli.debug_logging,
                csv: out.clone(),
                progress: !cli.no_progress,
                strategy: name,
                loading_started,
                observer: Some(Box::new(RailwaySummary::new())),
                jacobi_threads: false,
                input_derivatives: false,
            };
            let s = Engine::initialize(setup)?.run()?;
            if let Some(p) = summary {
                s.write(&p)?;
            }
            log::info!(
                "{} steps of {} s in {} s wall ({} s CPU); wrote {}",
                s.steps,
                master::output::num(s.step),
                sig(s.wall_s),
                sig(s.cpu_s),
                out.display()
            );
            Ok(())
        }
        Command::Run {
            system,
            stop,
            step,
            auto,
            out,
            order,
            starts,
            output_interval,
            outputs,
            strategy,
        } => {
            let order = match order {
                OrderArg::GaussSeidel => Order::GaussSeidel,
                OrderArg::Jacobi => Order::Jacobi,
            };
            let control = auto.control(step)?;
            // Under --step auto the engine's grid is the output grid.
            let (step, output_interval) = match step {
                StepArg::Fixed(h) => (h, output_interval),
                StepArg::Auto => {
                    let d = output_interval.unwrap_or(AUTO_OUTPUT_INTERVAL);
                    (d, Some(d))
                }
            };
            let setup = prepare(
                &system,
                &RunOptions {
                    stop,
                    step,
                    out_dir: &out,
                    order,
                    starts: &starts,
                    output_interval,
                    outputs: outputs.as_deref(),
                    debug_logging: cli.debug_logging,
                    progress: !cli.no_progress,
                    strategy: strategy.as_deref(),
                },
            )?;
            let setup = Setup {
                observer: Some(Box::new(RailwaySummary::new())),
                input_derivatives: auto.input_derivatives,
                ..setup
            };
            if control.is_some() {
                check_capable(&setup)?;
            }
            let engine = Engine::initialize(setup)?;
            log::debug!(
                "Initialization Mode: connected values agreed after {} passes",
                engine.init_passes()
            );
            let s = match &control {
                None => engine.run()?,
                Some(a) => engine.run_auto(&AutoStep {
                    history: Some(out.join("steps.csv")),
                    ..a.clone()
                })?,
            };
            let path = out.join("summary.json");
            s.write(&path)
                .with_context(|| format!("cannot write {}", path.display()))?;
            log_auto(&s);
            log::info!(
                "{} steps of {} s ({}) in {} s wall ({} s CPU, {} x real time); wrote {}",
                s.steps,
                master::output::num(s.step),
                order.as_str(),
                sig(s.wall_s),
                sig(s.cpu_s),
                s.rt_factor.map(sig).unwrap_or_else(|| "-".into()),
                out.display()
            );
            Ok(())
        }
        Command::Strategy {
            strategy,
            out,
            stop,
            step,
            auto,
            force_direction,
            order,
            fmu_dir,
        } => {
            let strategy = strategy.into();
            let order = match order {
                OrderArg::GaussSeidel => Order::GaussSeidel,
                OrderArg::Jacobi => Order::Jacobi,
            };
            let control = auto.control(step)?;
            let step = match step {
                StepArg::Fixed(h) => h,
                // The output grid (results.csv's 10 ms rows).
                StepArg::Auto => AUTO_OUTPUT_INTERVAL,
            };
            let options = StrategyOptions {
                strategy,
                out_dir: &out,
                stop,
                progress_clock: None,
                input_derivatives: auto.input_derivatives,
                step,
                force_direction: match force_direction {
                    ForceDirectionArg::Tangential => ForceDirection::Tangential,
                    ForceDirectionArg::CouplerLine => ForceDirection::CouplerLine,
                },
                order,
                fmu_dir: &fmu_dir,
                debug_logging: cli.debug_logging,
                progress: !cli.no_progress,
            };
            let s = master::strategy::run_with(&options, control.as_ref())?;
            log_auto(&s);
            log::info!(
                "strategy {}: {} steps of {} s in {} s wall ({} s CPU, {} x real time); wrote {}",
                s.strategy,
                s.steps,
                master::output::num(s.step),
                sig(s.wall_s),
                sig(s.cpu_s),
                s.rt_factor.map(sig).unwrap_or_else(|| "-".into()),
                out.display()
            );
            Ok(())
        }
        Command::Study {
            out,
            stop,
            strategies,
            steps,
            force_direction,
            fmu_dir,
        } => {
            let strategies: Vec<Strategy> = strategies.into_iter().map(Strategy::from).collect();
            let (steps_given, direction_given) = (steps.is_some(), force_direction.is_some());
            let steps = steps.unwrap_or_else(|| master::study::DEFAULT_STEPS.to_vec());
            let runs = master::study::run(&StudyOptions {
                out_dir: &out,
                stop,
                strategies: &strategies,
                steps: &steps,
                steps_given,
                direction_given,
                directions: match force_direction.unwrap_or(StudyDirectionArg::Tangential) {
                    StudyDirectionArg::Tangential => Directions::Tangential,
                    StudyDirectionArg::CouplerLine => Directions::CouplerLine,
                    StudyDirectionArg::Both => Directions::Both,
                },
                fmu_dir: &fmu_dir,
                debug_logging: cli.debug_logging,
                progress: !cli.no_progress,
            })?;
            log::info!(
                "study: {} runs; report {}",
                runs.len(),
                out.join("report.md").display()
            );
            Ok(())
        }
    }
}
