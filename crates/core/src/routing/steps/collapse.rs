//! OSRM's `collapseTurnInstructions` (osrm-backend `src/engine/guidance/collapse_turns.cpp`
//! and `collapse_scenario_detection.cpp`): turns in quick succession become one
//! instruction, as a driver takes them. A turn onto a short unnamed connector and the
//! name change behind it are one `turn` onto the road after it; two turns either side of
//! a staggered crossing are one `new name`; a short loop back is a `continue uturn`.
//!
//! The steps are drafts here: besides the announced maneuvers they hold OSRM's
//! `Suppressed` steps, one at every intersection passed on the obvious road. Those keep
//! the distance between two turns honest (a turn 25 m after another, with a side road
//! between them, is not collapsed) and can themselves become a maneuver when a turn is
//! folded into them. [`build_intersections`] folds what is left of them into the step
//! before, as OSRM's `buildIntersections` does.

use super::{ManeuverType, Modifier, RouteStep, elongate, have_same_name};

/// OSRM's `MAX_COLLAPSE_DISTANCE`: turns closer than this are one maneuver.
const MAX_COLLAPSE_DISTANCE_M: f64 = 30.0;
/// OSRM's `MAX_STAGGERED_DISTANCE`: kept short, the zig-zag must be plain to see.
const MAX_STAGGERED_DISTANCE_M: f64 = 3.0;
/// OSRM's `bearingsAreReversed` tolerance: bearings this close to opposite turn around.
const REVERSED_TOLERANCE_DEG: f64 = 35.0;
/// OSRM's `NARROW_TURN_ANGLE` (guidance/constants.hpp).
const NARROW_TURN_ANGLE_DEG: f64 = 35.0;

/// A step while turns are collapsed.
#[derive(Debug, Clone)]
pub(super) struct Draft {
    pub step: RouteStep,
    /// OSRM's `TurnType::Suppressed`: an intersection passed on the obvious road.
    pub suppressed: bool,
    /// OSRM's `Invalidate`d step (`TurnType::NoTurn`): merged into another.
    merged: bool,
    /// Position along the leg, which of two steps comes first.
    order: usize,
}

impl Draft {
    pub fn new(step: RouteStep, suppressed: bool, order: usize) -> Draft {
        Draft {
            step,
            suppressed,
            merged: false,
            order,
        }
    }

    fn kind(&self) -> ManeuverType {
        self.step.maneuver.kind
    }

    /// OSRM's `hasWaypointType`.
    fn waypoint(&self) -> bool {
        !self.merged && matches!(self.kind(), ManeuverType::Depart | ManeuverType::Arrive)
    }

    /// OSRM's `hasTurnType(step)`: neither merged nor a waypoint.
    fn turns(&self) -> bool {
        !self.merged && !self.waypoint()
    }

    /// OSRM's `hasTurnType(step, type)` for an announced type.
    fn is(&self, kind: ManeuverType) -> bool {
        self.turns() && !self.suppressed && self.kind() == kind
    }

    fn is_suppressed(&self) -> bool {
        self.turns() && self.suppressed
    }

    fn has(&self, modifier: Modifier) -> bool {
        self.step.maneuver.modifier == Some(modifier)
    }

    fn set(&mut self, kind: ManeuverType) {
        self.suppressed = false;
        self.step.maneuver.kind = kind;
    }

    fn set_modifier(&mut self, modifier: Modifier) {
        self.step.maneuver.modifier = Some(modifier);
    }

    /// OSRM's `hasRoundaboutType`.
    fn ring(&self) -> bool {
        !self.suppressed
            && matches!(
                self.kind(),
                ManeuverType::Roundabout
                    | ManeuverType::Rotary
                    | ManeuverType::RoundaboutTurn
                    | ManeuverType::ExitRoundabout
                    | ManeuverType::ExitRotary
            )
    }

    /// OSRM's `mode`: driving or on a ferry; a merged step has none.
    fn mode(&self) -> Option<bool> {
        (!self.merged).then_some(self.step.ferry)
    }

    /// OSRM's `numberOfAllowedTurns`: roads that may be entered at the maneuver.
    fn allowed_turns(&self) -> usize {
        self.step
            .intersections
            .first()
            .map_or(0, |x| x.entry.iter().filter(|&&e| e).count())
    }

    /// OSRM's `noIntermediaryIntersections`: every node passed after the maneuver has
    /// only the road in and the road out.
    fn undisturbed(&self) -> bool {
        self.step
            .intersections
            .iter()
            .skip(1)
            .all(|x| x.entry.len() == 2)
    }

    /// OSRM's `isShortAndUndisturbed`.
    fn short_and_undisturbed(&self) -> bool {
        self.step.distance_m <= MAX_COLLAPSE_DISTANCE_M && self.undisturbed()
    }

    /// Bearing of arrival (travel direction) and of departure at the maneuver.
    fn bearings(&self) -> Option<(f64, f64)> {
        let x = self.step.intersections.first()?;
        let arriving = f64::from(*x.bearings.get(x.in_road?)?);
        let leaving = f64::from(*x.bearings.get(x.out_road?)?);
        Some((reverse(arriving), leaving))
    }

    /// OSRM's turn angle at the maneuver: 180 straight on, below to the right.
    fn angle(&self) -> f64 {
        self.bearings().map_or(180.0, |(a, b)| angle_between(a, b))
    }
}

fn reverse(bearing: f64) -> f64 {
    (bearing + 180.0).rem_euclid(360.0)
}

/// OSRM's `angleBetween`: the turn from travelling along `entry` to along `exit`, 180
/// straight on, 90 a right turn, 270 a left one.
fn angle_between(entry: f64, exit: f64) -> f64 {
    (180.0 - (exit - entry)).rem_euclid(360.0)
}

fn deviation_from_straight(angle: f64) -> f64 {
    let d = (angle - 180.0).abs();
    d.min(360.0 - d)
}

/// OSRM's `getTurnDirection` on an angle of [`angle_between`].
fn direction(angle: f64) -> Modifier {
    Modifier::from_deviation(angle - 180.0)
}

fn is_left(m: Option<Modifier>) -> bool {
    matches!(
        m,
        Some(Modifier::Straight | Modifier::SlightLeft | Modifier::Left | Modifier::SharpLeft)
    )
}

fn is_right(m: Option<Modifier>) -> bool {
    matches!(
        m,
        Some(Modifier::Straight | Modifier::SlightRight | Modifier::Right | Modifier::SharpRight)
    )
}

/// OSRM's `areSameSide`.
fn same_side(a: &Draft, b: &Draft) -> bool {
    let (ma, mb) = (a.step.maneuver.modifier, b.step.maneuver.modifier);
    (is_left(ma) && is_left(mb)) || (is_right(ma) && is_right(mb))
}

/// OSRM's `bearingsAreReversed`.
fn reversed(bearing_in: f64, bearing_out: f64) -> bool {
    let left_turn = if bearing_out <= bearing_in {
        bearing_in - bearing_out
    } else {
        bearing_in + 360.0 - bearing_out
    };
    (left_turn - 180.0).abs() <= REVERSED_TOLERANCE_DEG
}

/// OSRM's `findTotalTurnAngle`: both turns as one where they go the same way (or the
/// first is short), else the first alone (a left then a right is no turn at all).
fn combined_angle(a: &Draft, b: &Draft) -> f64 {
    let (entry, exit) = if a.order <= b.order { (a, b) } else { (b, a) };
    let (Some((entry_in, entry_out)), Some((exit_in, exit_out))) =
        (entry.bearings(), exit.bearings())
    else {
        return entry.angle();
    };
    let exit_angle = angle_between(exit_in, exit_out);
    let entry_angle = angle_between(entry_in, entry_out);
    let total = angle_between(entry_in, exit_out);
    let use_total = deviation_from_straight(total) >= 0.5 * NARROW_TURN_ANGLE_DEG
        && (entry.step.distance_m < MAX_COLLAPSE_DISTANCE_M
            || (entry_angle <= 185.0 && exit_angle <= 185.0)
            || (entry_angle >= 175.0 && exit_angle >= 175.0));
    if use_total { total } else { entry_angle }
}

/// OSRM's `totalTurnAngle`: from arriving at the first to leaving the second.
fn total_angle(a: &Draft, b: &Draft) -> f64 {
    let (entry, exit) = if a.order <= b.order { (a, b) } else { (b, a) };
    match (entry.bearings(), exit.bearings()) {
        (Some((entry_in, _)), Some((_, exit_out))) => angle_between(entry_in, exit_out),
        _ => entry.angle(),
    }
}

/// OSRM's `haveSameName` on drafts.
fn same_name(a: &Draft, b: &Draft) -> bool {
    have_same_name(&a.step, &b.step)
}

/// OSRM's `name_id` equality: the same name and ref, empty ones included.
fn same_name_id(a: &Draft, b: &Draft) -> bool {
    a.step.name == b.step.name && a.step.reference == b.step.reference
}

/// A name change or a turn straight on.
fn is_name_change(d: &Draft, continue_counts: bool) -> bool {
    d.is(ManeuverType::NewName)
        || ((d.is(ManeuverType::Turn) || (continue_counts && d.is(ManeuverType::Continue)))
            && d.has(Modifier::Straight))
}

/// OSRM's `noBadUTurnCombination`.
fn no_bad_uturn(first: &Draft, second: &Draft) -> bool {
    let uturn = first.has(Modifier::Uturn) || second.has(Modifier::Uturn);
    !uturn
        || (first.is(ManeuverType::NewName) && second.has(Modifier::Uturn))
        || (second.is(ManeuverType::NewName) && first.has(Modifier::Uturn))
}

/// OSRM's `basicCollapsePreconditions` for two steps.
fn collapsible2(first: &Draft, second: &Draft) -> bool {
    !first.ring()
        && !second.ring()
        && !first.waypoint()
        && !second.waypoint()
        && first.mode().is_some()
        && first.mode() == second.mode()
        && no_bad_uturn(first, second)
}

/// OSRM's `basicCollapsePreconditions` for three steps (waypoints allowed first).
fn collapsible3(first: &Draft, second: &Draft, third: &Draft) -> bool {
    !first.ring()
        && !second.ring()
        && !third.ring()
        && first.mode().is_some()
        && first.mode() == second.mode()
        && second.mode() == third.mode()
        && (no_bad_uturn(first, second) || no_bad_uturn(second, third))
}

fn is_staggered(prior: &Draft, entering: &Draft, leaving: &Draft) -> bool {
    if entering.kind().enters_ring() || leaving.kind().enters_ring() {
        return false;
    }
    let right = |a: f64| a > 45.0 && a < 135.0;
    let left = |a: f64| a > 225.0 && a < 315.0;
    let (a, b) = (entering.angle(), leaving.angle());
    let zig_zag = (left(a) && right(b)) || (right(a) && left(b));
    let intermediary_mode_change =
        prior.mode() == leaving.mode() && entering.mode() != leaving.mode();
    entering.step.distance_m < MAX_STAGGERED_DISTANCE_M
        && zig_zag
        && !intermediary_mode_change
        && prior.mode() == entering.mode()
        && entering.undisturbed()
}

/// OSRM's `isLinkRoad`: a short unnamed piece between two named roads.
fn is_link_road(prior: &Draft, link: &Draft, after: &Draft) -> bool {
    link.step.distance_m <= 2.0 * MAX_COLLAPSE_DISTANCE_M
        && link.step.name.is_empty()
        && !prior.step.name.is_empty()
        && !after.step.name.is_empty()
        && link.undisturbed()
}

fn is_uturn(prior: &Draft, entering: &Draft, leaving: &Draft) -> bool {
    if !collapsible3(prior, entering, leaving) {
        return false;
    }
    if !(entering.is(ManeuverType::Turn)
        || entering.is(ManeuverType::Continue)
        || entering.is(ManeuverType::EndOfRoad))
    {
        return false;
    }
    let (Some((arriving, _)), Some((_, leaving_out))) = (entering.bearings(), leaving.bearings())
    else {
        return false;
    };
    if !reversed(arriving, leaving_out) || !same_name(prior, leaving) {
        return false;
    }
    entering.short_and_undisturbed()
        || is_link_road(prior, entering, leaving)
        || (leaving.allowed_turns() == 1 && entering.undisturbed())
}

fn is_name_oscillation(prior: &Draft, entering: &Draft, leaving: &Draft) -> bool {
    if !collapsible3(prior, entering, leaving) {
        return false;
    }
    let changes = is_name_change(entering, false)
        && (is_name_change(leaving, false)
            || (leaving.is_suppressed()
                && leaving.step.name.is_empty()
                && leaving.step.reference.is_empty()));
    changes && (same_name_id(prior, leaving) || same_name(prior, leaving))
}

fn preceded_by_name_change(prior: &Draft, entering: &Draft, leaving: &Draft) -> bool {
    collapsible3(prior, entering, leaving)
        && entering.short_and_undisturbed()
        && is_name_change(entering, true)
        && leaving.turns()
        && !leaving.suppressed
}

fn preceded_by_suppressed_direction(entering: &Draft, leaving: &Draft) -> bool {
    collapsible2(entering, leaving)
        && entering.short_and_undisturbed()
        && entering.allowed_turns() > 1
        && entering.is_suppressed()
        && !entering.has(Modifier::Straight)
        && leaving.turns()
        && !leaving.suppressed
        && same_side(entering, leaving)
}

fn suppressed_straight_between_turns(entering: &Draft, center: &Draft, leaving: &Draft) -> bool {
    if !collapsible3(entering, center, leaving) {
        return false;
    }
    let (de, dc) = (entering.step.distance_m, center.step.distance_m);
    let short = de < 0.8 * MAX_COLLAPSE_DISTANCE_M && dc < 0.8 * MAX_COLLAPSE_DISTANCE_M;
    let similar = (de < 5.0 && dc < 5.0) || de.min(dc) / de.max(dc) > 0.75;
    let types = center.is_suppressed()
        && center.has(Modifier::Straight)
        && (entering.is(ManeuverType::Turn) || entering.is(ManeuverType::Continue))
        && (leaving.is(ManeuverType::Turn)
            || leaving.is(ManeuverType::Continue)
            || leaving.is(ManeuverType::OnRamp));
    let total = total_angle(entering, leaving);
    short
        && similar
        && types
        && total > NARROW_TURN_ANGLE_DEG
        && total < 360.0 - NARROW_TURN_ANGLE_DEG
}

fn succeeded_by_name_change(entering: &Draft, leaving: &Draft) -> bool {
    if !collapsible2(entering, leaving) {
        return false;
    }
    let within = entering.step.distance_m <= 1.5 * MAX_COLLAPSE_DISTANCE_M;
    let strong = leaving.is(ManeuverType::NewName) && leaving.has(Modifier::Straight) && within;
    let choiceless = leaving.is(ManeuverType::NewName) && leaving.allowed_turns() == 1 && within;
    (entering.short_and_undisturbed() || strong || choiceless)
        && is_name_change(leaving, true)
        && entering.turns()
        && !entering.suppressed
}

fn name_change_right_after_suppressed(entering: &Draft, leaving: &Draft) -> bool {
    collapsible2(entering, leaving)
        && entering.step.distance_m < 0.25 * MAX_COLLAPSE_DISTANCE_M
        && entering.is_suppressed()
        && leaving.is(ManeuverType::NewName)
}

fn succeeded_by_suppressed_direction(entering: &Draft, leaving: &Draft) -> bool {
    collapsible2(entering, leaving)
        && entering.short_and_undisturbed()
        && leaving.is_suppressed()
        && !leaving.has(Modifier::Straight)
        && entering.turns()
        && !entering.suppressed
        && same_side(entering, leaving)
}

fn close_choiceless_turn_after_turn(entering: &Draft, leaving: &Draft) -> bool {
    collapsible2(entering, leaving)
        && entering.short_and_undisturbed()
        && !entering.has(Modifier::Straight)
        && leaving.allowed_turns() == 1
        && !leaving.is_suppressed()
}

fn double_choiceless(entering: &Draft, leaving: &Draft) -> bool {
    collapsible2(entering, leaving)
        && leaving.allowed_turns() == 1
        && entering.step.intersections.len() == 2
        && entering
            .step
            .intersections
            .last()
            .is_some_and(|x| x.entry.iter().filter(|&&e| e).count() == 1)
        && entering.step.distance_m < 1.5 * MAX_COLLAPSE_DISTANCE_M
}

fn straight_turn_followed_by_choiceless(entering: &Draft, leaving: &Draft) -> bool {
    collapsible2(entering, leaving)
        && entering.step.distance_m <= 2.0 * MAX_COLLAPSE_DISTANCE_M
        && (entering.is(ManeuverType::Continue) || entering.is(ManeuverType::Turn))
        && entering.has(Modifier::Straight)
        && leaving.allowed_turns() == 1
        && entering.undisturbed()
}

/// How the maneuver of two combined steps is decided.
enum Combined<'a> {
    /// OSRM's `AdjustToCombinedTurnStrategy`, given the step before the first.
    Turn(&'a Draft),
    /// OSRM's `StaggeredTurnStrategy`, given the step before the first.
    Staggered(&'a Draft),
    /// OSRM's `SetFixedInstructionStrategy` with `continue uturn`.
    Uturn,
    /// OSRM's `NoModificationStrategy`.
    Keep,
}

/// OSRM's `AdjustToCombinedTurnStrategy`: `at` takes the turn of both.
fn adjust_to_combined_turn(prior: &Draft, at: &mut Draft, from: &Draft) {
    let angle = combined_angle(at, from);
    let modifier = if at.is(ManeuverType::Fork) || at.is(ManeuverType::Merge) {
        at.step
            .maneuver
            .modifier
            .unwrap_or_else(|| direction(angle))
    } else {
        direction(angle)
    };
    let non_turn = |d: &Draft| {
        d.is(ManeuverType::NewName)
            || ((d.is(ManeuverType::Turn) || d.is(ManeuverType::Continue))
                && d.has(Modifier::Straight))
    };
    let same = same_name(prior, from);
    if non_turn(from) || non_turn(at) || at.is_suppressed() {
        if at.is_suppressed() {
            if modifier == Modifier::Straight {
                at.set(ManeuverType::NewName);
            } else {
                at.set(if same {
                    ManeuverType::Continue
                } else {
                    ManeuverType::Turn
                });
            }
        } else if (at.is(ManeuverType::NewName)
            && from.is_suppressed()
            && modifier != Modifier::Straight)
            || (at.is(ManeuverType::Continue) && !same)
        {
            at.set(ManeuverType::Turn);
        } else if at.is(ManeuverType::Turn) && !from.is_suppressed() && same {
            at.set(ManeuverType::Continue);
        }
    } else if from.is(ManeuverType::OnRamp) {
        at.set(ManeuverType::OnRamp);
    } else if at.is(ManeuverType::Turn) && from.is(ManeuverType::Turn) && same {
        at.set(ManeuverType::Continue);
    } else if at.is(ManeuverType::Continue) && from.is(ManeuverType::Turn) && !same {
        at.set(ManeuverType::Turn);
    }
    at.set_modifier(modifier);
}

fn apply(how: &Combined<'_>, at: &mut Draft, from: &Draft) {
    match how {
        Combined::Turn(prior) => adjust_to_combined_turn(prior, at, from),
        Combined::Staggered(prior) => {
            at.set_modifier(Modifier::Straight);
            if same_name(prior, from) {
                at.suppressed = true;
            } else {
                at.set(ManeuverType::NewName);
            }
        }
        Combined::Uturn => {
            at.set(ManeuverType::Continue);
            at.set_modifier(Modifier::Uturn);
        }
        Combined::Keep => {}
    }
}

/// OSRM's `combineRouteSteps`: `at` takes the maneuver `how` decides, the road and signs
/// of `after` (when `signage`), and everything `after` drove; `after` is merged away.
fn combine(steps: &mut [Draft], at: usize, after: usize, how: Combined<'_>, signage: bool) {
    let next = steps[after].clone();
    let here = &mut steps[at];
    apply(&how, here, &next);
    if signage {
        here.step.name.clone_from(&next.step.name);
        here.step.reference.clone_from(&next.step.reference);
        here.step.destinations.clone_from(&next.step.destinations);
        here.step.exits.clone_from(&next.step.exits);
    }
    elongate(&mut here.step, next.step);
    steps[after].merged = true;
}

/// `combine` with a strategy that reads a third step (cloned: it may be either).
fn combine_turn(steps: &mut [Draft], at: usize, after: usize, prior: usize) {
    let prior = steps[prior].clone();
    combine(steps, at, after, Combined::Turn(&prior), true);
}

fn next_turn(steps: &[Draft], i: usize) -> Option<usize> {
    (i + 1..steps.len()).find(|&j| steps[j].turns() || steps[j].waypoint())
}

fn previous_turn(steps: &[Draft], i: usize) -> Option<usize> {
    (0..i)
        .rev()
        .find(|&j| steps[j].turns() || steps[j].waypoint())
}

/// OSRM's `collapseTurnInstructions` (without sliproads, which ecoroute does not type).
pub(super) fn collapse_turn_instructions(mut steps: Vec<Draft>) -> Vec<Draft> {
    if steps.len() <= 2 {
        return steps;
    }
    let mut i = 1;
    while i + 1 < steps.len() {
        if collapse_at(&mut steps, i).is_none() {
            break;
        }
        i += 1;
    }
    steps
}

/// One step of the loop; `None` where OSRM's loop stops (the next turn is the arrival).
fn collapse_at(steps: &mut [Draft], i: usize) -> Option<()> {
    let current = &steps[i];
    if (current.kind().enters_ring() && !current.suppressed) || !current.turns() {
        return Some(());
    }
    let next = next_turn(steps, i)?;
    if steps[next].waypoint() {
        return None;
    }
    let previous = previous_turn(steps, i)?;
    if steps[i].mode() != steps[next].mode() {
        return Some(());
    }
    let (p, c, n) = (&steps[previous], &steps[i], &steps[next]);
    if is_staggered(p, c, n) {
        let prior = p.clone();
        combine(steps, i, next, Combined::Staggered(&prior), true);
    } else if is_uturn(p, c, n) {
        combine(steps, i, next, Combined::Uturn, true);
    } else if is_name_oscillation(p, c, n) {
        combine(steps, i, next, Combined::Keep, false);
        combine(steps, previous, i, Combined::Keep, false);
    } else if preceded_by_name_change(p, c, n) || preceded_by_suppressed_direction(c, n) {
        let (prior, from) = (p.clone(), c.clone());
        adjust_to_combined_turn(&prior, &mut steps[next], &from);
        combine(steps, previous, i, Combined::Keep, false);
    } else if succeeded_by_name_change(c, n)
        || name_change_right_after_suppressed(c, n)
        || succeeded_by_suppressed_direction(c, n)
        || close_choiceless_turn_after_turn(c, n)
        || straight_turn_followed_by_choiceless(c, n)
    {
        combine_turn(steps, i, next, previous);
    } else if suppressed_straight_between_turns(p, c, n) {
        let far_back = previous_turn(steps, previous).unwrap_or(previous);
        combine(steps, previous, i, Combined::Keep, false);
        combine_turn(steps, previous, next, far_back);
    }
    // Some collapses only show after a first one (a name change right after a u-turn on a
    // dual carriageway).
    if steps[i].turns()
        && let Some(new_next) = next_turn(steps, i)
        && double_choiceless(&steps[i], &steps[new_next])
    {
        combine_turn(steps, i, new_next, previous);
    }
    if steps[i].turns()
        && !steps[previous].waypoint()
        && let Some(far_back) = previous_turn(steps, previous)
        && is_uturn(&steps[far_back], &steps[previous], &steps[i])
    {
        combine(steps, previous, i, Combined::Uturn, true);
    }
    Some(())
}

/// OSRM's `buildIntersections`: every suppressed step still standing is an intersection
/// of the step before; merged steps are gone.
pub(super) fn build_intersections(steps: Vec<Draft>) -> Vec<RouteStep> {
    let mut out: Vec<RouteStep> = Vec::with_capacity(steps.len());
    for d in steps {
        if d.merged {
            continue;
        }
        match out.last_mut() {
            Some(last) if d.suppressed => elongate(last, d.step),
            _ => out.push(d.step),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::{Intersection, Maneuver};
    use super::*;

    /// A step at a node where the road arrived on leaves at `in_bearing` (pointing back)
    /// and the route leaves at `out_bearing`; `others` are further roads, all enterable.
    fn step(
        kind: ManeuverType,
        modifier: Option<Modifier>,
        name: &str,
        distance_m: f64,
        (in_bearing, out_bearing): (u16, u16),
        others: &[u16],
    ) -> RouteStep {
        let mut bearings = vec![in_bearing, out_bearing];
        bearings.extend_from_slice(others);
        bearings.sort_unstable();
        let at = |b: u16| bearings.iter().position(|&x| x == b);
        RouteStep {
            distance_m,
            duration_s: distance_m / 10.0,
            energy_wh: distance_m / 10.0,
            geometry: vec![[0.0, 0.0], [0.0, 0.001]],
            name: name.to_string(),
            reference: String::new(),
            destinations: String::new(),
            exits: String::new(),
            ferry: false,
            maneuver: Maneuver {
                location: [0.0, 0.0],
                bearing_before: f64::from((in_bearing + 180) % 360),
                bearing_after: f64::from(out_bearing),
                kind,
                modifier,
                exit: None,
            },
            intersections: vec![Intersection {
                location: [0.0, 0.0],
                entry: bearings.iter().map(|&b| b != in_bearing).collect(),
                in_road: at(in_bearing),
                out_road: at(out_bearing),
                bearings,
                lanes: Vec::new(),
            }],
        }
    }

    fn depart(name: &str, distance_m: f64) -> RouteStep {
        let mut s = step(ManeuverType::Depart, None, name, distance_m, (180, 0), &[]);
        s.intersections[0].in_road = None;
        s
    }

    fn arrive(name: &str) -> RouteStep {
        step(ManeuverType::Arrive, None, name, 0.0, (180, 0), &[])
    }

    fn run(steps: Vec<(RouteStep, bool)>) -> Vec<(ManeuverType, Option<Modifier>, String, f64)> {
        let drafts = steps
            .into_iter()
            .enumerate()
            .map(|(k, (s, suppressed))| Draft::new(s, suppressed, k))
            .collect();
        build_intersections(collapse_turn_instructions(drafts))
            .into_iter()
            .map(|s| {
                let m = s.maneuver;
                (m.kind, m.modifier, s.name, s.distance_m)
            })
            .collect()
    }

    #[test]
    fn a_turn_onto_a_short_connector_is_a_turn_onto_the_road_after_it() {
        let out = run(vec![
            (depart("Main Street", 300.0), false),
            (
                step(
                    ManeuverType::Turn,
                    Some(Modifier::Right),
                    "",
                    20.0,
                    (180, 90),
                    &[0],
                ),
                false,
            ),
            (
                step(
                    ManeuverType::NewName,
                    Some(Modifier::Straight),
                    "Mill Lane",
                    200.0,
                    (270, 95),
                    &[],
                ),
                false,
            ),
            (arrive("Mill Lane"), false),
        ]);
        assert_eq!(out.len(), 3, "{out:?}");
        assert_eq!(out[1].0, ManeuverType::Turn);
        assert_eq!(out[1].1, Some(Modifier::Right));
        assert_eq!(out[1].2, "Mill Lane");
        assert!((out[1].3 - 220.0).abs() < 1e-9);
    }

    #[test]
    fn an_intersection_between_two_maneuvers_keeps_them_apart() {
        let out = run(vec![
            (depart("Main Street", 300.0), false),
            (
                step(
                    ManeuverType::Turn,
                    Some(Modifier::Right),
                    "",
                    15.0,
                    (180, 90),
                    &[0],
                ),
                false,
            ),
            // A side road 15 m on: the connector passes an intersection before the name
            // changes, so the driver sees two maneuvers.
            (
                step(
                    ManeuverType::Turn,
                    Some(Modifier::Straight),
                    "",
                    15.0,
                    (270, 90),
                    &[0],
                ),
                true,
            ),
            (
                step(
                    ManeuverType::NewName,
                    Some(Modifier::Straight),
                    "Mill Lane",
                    200.0,
                    (270, 95),
                    &[],
                ),
                false,
            ),
            (arrive("Mill Lane"), false),
        ]);
        let kinds: Vec<_> = out.iter().map(|s| (s.0, s.2.as_str(), s.3)).collect();
        assert_eq!(
            kinds,
            vec![
                (ManeuverType::Depart, "Main Street", 300.0),
                (ManeuverType::Turn, "", 30.0),
                (ManeuverType::NewName, "Mill Lane", 200.0),
                (ManeuverType::Arrive, "Mill Lane", 0.0),
            ]
        );
    }

    #[test]
    fn two_left_turns_back_onto_the_same_road_are_a_uturn() {
        let out = run(vec![
            (depart("Main Street", 300.0), false),
            (
                step(
                    ManeuverType::Turn,
                    Some(Modifier::Left),
                    "",
                    20.0,
                    (180, 270),
                    &[0],
                ),
                false,
            ),
            (
                step(
                    ManeuverType::Turn,
                    Some(Modifier::Left),
                    "Main Street",
                    400.0,
                    (90, 180),
                    &[0],
                ),
                false,
            ),
            (arrive("Main Street"), false),
        ]);
        assert_eq!(out.len(), 3, "{out:?}");
        assert_eq!(out[1].0, ManeuverType::Continue);
        assert_eq!(out[1].1, Some(Modifier::Uturn));
        assert_eq!(out[1].2, "Main Street");
    }

    #[test]
    fn angles_follow_osrm() {
        assert_eq!(angle_between(0.0, 0.0), 180.0);
        assert_eq!(angle_between(0.0, 90.0), 90.0);
        assert_eq!(angle_between(0.0, 270.0), 270.0);
        assert!(reversed(0.0, 180.0));
        assert!(reversed(350.0, 200.0));
        assert!(!reversed(0.0, 90.0));
        assert_eq!(direction(150.0), Modifier::SlightRight);
        assert_eq!(direction(300.0), Modifier::Left);
    }
}
