# Kinematic knowledge base K of RelAfford6D (§3.1): every movable part relation
# (primary part, anchor part, action token) of the 46 PartNet-Mobility categories.
#
# Built from tables aggregated from public PartNet-Mobility metadata, not in this repository
# (labels, joint classes, parents and ranges of 214 public PartNet-Mobility objects plus
# dataset-wide label lists; docs/knowledge.md). Schema: relations.schema.json.
#
# Per category:
#   name        canonical lowercase category name (what scenes and topologies use)
#   partnet     the PartNet-Mobility category name (also accepted in instructions)
#   evidence    coverage status from partnet_coverage.tsv: full | thin | labels
#   prior       number of objects of the category in PartNet-Mobility (A3VLM id list);
#               breaks ties when an instruction names only a part ("open the drawer")
#   synonyms    other words for the category ("fridge")
#   relations   the first relation is the category's default (what "open the X" means)
# Per relation:
#   primary     the part the gripper holds (canonical part name, lowercase, spaces)
#   anchor      the body it moves relative to
#   partnet_label  the semantics.txt label(s) of the moving link, '|'-separated
#   action      pull | push | rotate | lift | press | slide | twist
#   joint       revolute | prismatic | helical (a screw: slider+ in semantics.txt)
#   axis_rule   front_normal | far_edge_of_front | shared_edge | own_axis (docs/architecture.md)
#   open        default opening change: degrees for revolute/helical, metres for prismatic
#   close       closed position in the same unit (default 0)
#   pitch       helical only: advance along the axis per radian (m/rad)
#   hinge       far_edge_of_front only, optional: vertical (a side edge: fridges, microwaves,
#               safes, cabinets) | bottom (a drop-down door: ovens, dishwashers); without it
#               the door's shape and position choose the edge
#   words       phrases that name this part in instructions ("door", "tap handle")
#   sources     evidence tags from the tables: OBJ, MS, RG, A3
#   common_sense  true where the anchor, action or target was completed from common sense
#               because the tables only show the label's presence (A3/RG/MS) or no limits
#
# Naming: part names are semantics labels with '_' -> ' '; a 'rotation_'/'translation_' prefix
# is dropped unless the category has both (then 'rotating X' / 'sliding X'); an anchor that is
# itself a moving label becomes 'fixed X'. Door-like links the gripper opens by their handle
# are named 'door handle' (the part segmented and grasped), 'drawer' links 'drawer handle'.
# Prismatic ranges in the tables are in unit-normalised object units, so metric targets are
# chosen for typical real object sizes. For 'press' relations a positive coordinate pushes the
# primary into the anchor (against the front_normal outward normal).
version: 1
categories:
  - name: bottle
    partnet: Bottle
    evidence: full
    prior: 55
    synonyms: [bottle, water bottle, flask, jar]
    relations:
      - {primary: lid, anchor: bottle body, partnet_label: lid|rotation_lid, action: twist, joint: helical, axis_rule: own_axis, open: 180, pitch: 0.0007, words: [lid, cap, screw cap, bottle cap, top], sources: [OBJ]}
      - {primary: sliding lid, anchor: bottle body, partnet_label: translation_lid, action: pull, joint: prismatic, axis_rule: front_normal, open: 0.01, words: [sliding lid, pull cap, push-pull cap, sport cap, pop-up cap, spout cap], sources: [OBJ]}
  - name: box
    partnet: Box
    evidence: full
    prior: 28
    synonyms: [box, chest, crate, case, casket, jewelry box, toolbox]
    relations:
      - {primary: lid, anchor: box body, partnet_label: rotation_lid, action: lift, joint: revolute, axis_rule: shared_edge, open: 80, words: [lid, cover, top, flap], sources: [OBJ]}
      - {primary: handle, anchor: box body, partnet_label: handle, action: lift, joint: revolute, axis_rule: shared_edge, open: 90, words: [handle, carry handle, carrying handle], sources: [OBJ]}
      - {primary: lock, anchor: box body, partnet_label: lock, action: rotate, joint: revolute, axis_rule: shared_edge, open: 25, words: [lock, latch, clasp, hasp], sources: [OBJ], note: "one object hinges the lock on the lid (0..102 deg)"}
      - {primary: drawer handle, anchor: box body, partnet_label: drawer, action: pull, joint: prismatic, axis_rule: front_normal, open: 0.08, words: [drawer, drawer handle], sources: [RG], common_sense: true}
  - name: bucket
    partnet: Bucket
    evidence: full
    prior: 36
    synonyms: [bucket, pail]
    relations:
      - {primary: handle, anchor: bucket body, partnet_label: handle, action: lift, joint: revolute, axis_rule: shared_edge, open: 90, words: [handle, bail, carry handle], sources: [OBJ], note: "the tables' 254 deg median is the full swing; 90 deg raises it upright"}
  - name: camera
    partnet: Camera
    evidence: thin
    prior: 37
    synonyms: [camera, digital camera, dslr]
    relations:
      - {primary: lid, anchor: camera body, partnet_label: lid, action: slide, joint: prismatic, axis_rule: shared_edge, open: 0.02, words: [lid, cover, lens cover, battery cover, flap], sources: [A3], common_sense: true}
      - {primary: button, anchor: camera body, partnet_label: button, action: press, joint: prismatic, axis_rule: front_normal, open: 0.003, words: [button, shutter button, shutter, shutter release], sources: [OBJ]}
      - {primary: knob, anchor: camera body, partnet_label: knob, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [knob, dial, mode dial], sources: [A3], common_sense: true}
      - {primary: lens, anchor: camera body, partnet_label: lens, action: twist, joint: revolute, axis_rule: own_axis, open: 90, words: [lens, zoom ring, focus ring, lens ring], sources: [A3], common_sense: true}
      - {primary: slider, anchor: camera body, partnet_label: slider, action: slide, joint: prismatic, axis_rule: shared_edge, open: 0.01, words: [slider, slide switch, sliding switch, switch], sources: [A3], common_sense: true}
      - {primary: toggle button, anchor: camera body, partnet_label: toggle_button, action: press, joint: revolute, axis_rule: shared_edge, open: 15, words: [toggle button, toggle, power switch, switch], sources: [A3], common_sense: true}
  - name: cart
    partnet: Cart
    evidence: labels
    prior: 61
    synonyms: [cart, trolley, shopping cart, wagon, handcart]
    relations:
      - {primary: wheel, anchor: cart body, partnet_label: wheel, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [wheel, wheels], sources: [A3], common_sense: true}
      - {primary: caster, anchor: cart body, partnet_label: caster, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [caster, castor, swivel wheel], sources: [A3], common_sense: true}
      - {primary: steering wheel, anchor: cart body, partnet_label: steering_wheel, action: rotate, joint: revolute, axis_rule: own_axis, open: 45, words: [steering wheel, steering, steering handle], sources: [A3], common_sense: true}
  - name: chair
    partnet: Chair
    evidence: thin
    prior: 76
    synonyms: [chair, office chair, swivel chair, armchair]
    relations:
      - {primary: seat, anchor: chair leg, partnet_label: seat, action: twist, joint: helical, axis_rule: own_axis, open: 90, pitch: 0.01, words: [seat, swivel seat, seat height], sources: [OBJ], note: "a gas-lift swivel seat: screw with unlimited rotation"}
      - {primary: folding seat, anchor: chair leg, partnet_label: seat, action: lift, joint: revolute, axis_rule: shared_edge, open: 90, words: [folding seat, fold-up seat, flip seat, flip-up seat], sources: [RG], common_sense: true}
      - {primary: body, anchor: chair leg, partnet_label: rotation_body, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [body, upper body, backrest], sources: [A3], common_sense: true}
      - {primary: lever, anchor: chair leg, partnet_label: lever, action: pull, joint: revolute, axis_rule: shared_edge, open: 20, words: [lever, height lever, adjustment lever], sources: [A3], common_sense: true}
      - {primary: knob, anchor: chair leg, partnet_label: knob, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [knob, tension knob], sources: [A3], common_sense: true}
      - {primary: caster, anchor: chair leg, partnet_label: caster, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [caster, castor, swivel caster], sources: [OBJ]}
      - {primary: wheel, anchor: caster, partnet_label: wheel, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [wheel, wheels], sources: [OBJ]}
  - name: clock
    partnet: Clock
    evidence: labels
    prior: 31
    synonyms: [clock, alarm clock, wall clock]
    relations:
      - {primary: hand, anchor: clock body, partnet_label: hand, action: rotate, joint: revolute, axis_rule: own_axis, open: 30, words: [hand, hands, minute hand, hour hand, clock hand], sources: [A3], common_sense: true}
      - {primary: alarm ring, anchor: clock body, partnet_label: alarm_ring, action: press, joint: prismatic, axis_rule: front_normal, open: 0.005, words: [alarm ring, alarm, alarm button, bell], sources: [A3], common_sense: true}
  - name: coffee machine
    partnet: CoffeeMachine
    evidence: thin
    prior: 54
    synonyms: [coffee machine, coffee maker, espresso machine, coffeemaker]
    relations:
      - {primary: lid, anchor: coffee machine body, partnet_label: lid, action: lift, joint: prismatic, axis_rule: front_normal, open: 0.02, words: [lid, top lid, cover], sources: [OBJ]}
      - {primary: button, anchor: coffee machine body, partnet_label: button, action: press, joint: prismatic, axis_rule: front_normal, open: 0.004, words: [button, start button, power button, brew button], sources: [OBJ]}
      - {primary: container, anchor: coffee machine body, partnet_label: container, action: pull, joint: prismatic, axis_rule: front_normal, open: 0.05, words: [container, water tank, tank, carafe, pot, drip tray, reservoir], sources: [OBJ]}
      - {primary: container lid, anchor: container, partnet_label: lid, action: lift, joint: prismatic, axis_rule: front_normal, open: 0.02, words: [container lid, tank lid, water tank lid, carafe lid], sources: [OBJ]}
      - {primary: knob, anchor: coffee machine body, partnet_label: knob, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [knob, dial, steam knob], sources: [OBJ]}
      - {primary: lever, anchor: coffee machine body, partnet_label: lever, action: pull, joint: revolute, axis_rule: shared_edge, open: 51, words: [lever, handle], sources: [OBJ]}
      - {primary: rotating slider, anchor: coffee machine body, partnet_label: rotation_slider, action: rotate, joint: revolute, axis_rule: own_axis, open: 40, words: [rotating slider, rotary slider, rotary selector], sources: [OBJ]}
      - {primary: slider, anchor: coffee machine body, partnet_label: slider, action: slide, joint: prismatic, axis_rule: shared_edge, open: 0.02, words: [slider, sliding switch], sources: [A3], common_sense: true}
      - {primary: portafilter, anchor: coffee machine body, partnet_label: portafilter, action: twist, joint: revolute, axis_rule: own_axis, open: 45, words: [portafilter, filter holder, group handle, brew basket], sources: [A3], common_sense: true}
      - {primary: rotating container, anchor: coffee machine body, partnet_label: rotation_container, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [rotating container, bean hopper, hopper, rotating tank], sources: [A3], common_sense: true}
      - {primary: rotating lid, anchor: coffee machine body, partnet_label: rotation_lid, action: lift, joint: revolute, axis_rule: shared_edge, open: 90, words: [rotating lid, hinged lid, flip lid, capsule lid], sources: [A3], common_sense: true}
      - {primary: rotor, anchor: coffee machine body, partnet_label: rotor, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [rotor, grinder, burr], sources: [A3], common_sense: true}
      - {primary: toggle button, anchor: coffee machine body, partnet_label: toggle_button, action: press, joint: revolute, axis_rule: shared_edge, open: 15, words: [toggle button, toggle, power switch, switch, rocker switch], sources: [A3], common_sense: true}
      - {primary: wheel, anchor: coffee machine body, partnet_label: wheel, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [wheel, adjustment wheel], sources: [A3], common_sense: true}
  - name: dishwasher
    partnet: Dishwasher
    evidence: thin
    prior: 42
    synonyms: [dishwasher, dish washer, dishwashing machine]
    relations:
      - {primary: door handle, anchor: dishwasher body, partnet_label: rotation_door, action: pull, joint: revolute, axis_rule: far_edge_of_front, hinge: bottom, open: 70, words: [door, door handle, handle, front door], sources: [OBJ], note: "door hinged at the bottom (the front edge farthest from the horizontal handle); the tables give 0..90 deg"}
      - {primary: shelf, anchor: dishwasher body, partnet_label: shelf, action: pull, joint: prismatic, axis_rule: front_normal, open: 0.30, words: [shelf, rack, dish rack, basket, tray], sources: [OBJ]}
      - {primary: button, anchor: dishwasher body, partnet_label: button, action: press, joint: prismatic, axis_rule: front_normal, open: 0.004, words: [button, start button, power button], sources: [OBJ]}
      - {primary: knob, anchor: dishwasher body, partnet_label: knob, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [knob, dial, program dial], sources: [A3], common_sense: true}
  - name: dispenser
    partnet: Dispenser
    evidence: labels
    prior: 57
    synonyms: [dispenser, soap dispenser, lotion bottle, pump bottle, soap pump]
    relations:
      - {primary: lid, anchor: dispenser body, partnet_label: lid, action: twist, joint: revolute, axis_rule: own_axis, open: 180, words: [lid, cap, top, screw cap], sources: [A3], common_sense: true}
      - {primary: pressing lid, anchor: dispenser body, partnet_label: pressing_lid, action: press, joint: prismatic, axis_rule: front_normal, open: 0.01, words: [pressing lid, pump, pump head, pump top, plunger], sources: [A3], common_sense: true}
      - {primary: handle, anchor: dispenser body, partnet_label: handle, action: press, joint: revolute, axis_rule: shared_edge, open: 30, words: [handle, trigger, lever], sources: [A3], common_sense: true}
      - {primary: nose, anchor: dispenser body, partnet_label: nose, action: rotate, joint: revolute, axis_rule: own_axis, open: 45, words: [nose, nozzle, spout], sources: [A3], common_sense: true}
  - name: display
    partnet: Display
    evidence: labels
    prior: 37
    synonyms: [display, monitor, computer monitor, screen display, tv, television]
    relations:
      - {primary: rotating screen, anchor: display base, partnet_label: rotation_screen, action: rotate, joint: revolute, axis_rule: shared_edge, open: 20, words: [rotating screen, screen, panel, monitor screen], sources: [A3], common_sense: true}
      - {primary: sliding screen, anchor: display base, partnet_label: translation_screen, action: slide, joint: prismatic, axis_rule: shared_edge, open: 0.08, words: [sliding screen, screen height, height adjustment], sources: [A3], common_sense: true}
      - {primary: button, anchor: display base, partnet_label: button, action: press, joint: prismatic, axis_rule: front_normal, open: 0.003, words: [button, power button], sources: [A3], common_sense: true}
  - name: door
    partnet: Door
    evidence: thin
    prior: 35
    synonyms: [door, room door, front door, entrance door, doorway]
    relations:
      - {primary: door handle, anchor: door frame, partnet_label: rotation_door, action: rotate, joint: revolute, axis_rule: far_edge_of_front, hinge: vertical, open: 70, words: [door, door handle, handle, doorknob, door knob, door leaf], sources: [OBJ], note: "one RoboGen example hinges a second leaf on the first (bifold door)"}
      - {primary: sliding door, anchor: door frame, partnet_label: translation_door, action: slide, joint: prismatic, axis_rule: shared_edge, open: 0.5, words: [sliding door, slider door, pocket door, barn door], sources: [A3], common_sense: true}
  - name: eyeglasses
    partnet: Eyeglasses
    evidence: labels
    prior: 65
    synonyms: [eyeglasses, glasses, spectacles, sunglasses, specs]
    relations:
      - {primary: leg, anchor: glasses body, partnet_label: leg, action: rotate, joint: revolute, axis_rule: shared_edge, open: 90, words: [leg, legs, temple, temples, arm, arms], sources: [A3], common_sense: true}
  - name: fan
    partnet: Fan
    evidence: labels
    prior: 81
    synonyms: [fan, electric fan, desk fan, ceiling fan, table fan]
    relations:
      - {primary: button, anchor: fan frame, partnet_label: button, action: press, joint: prismatic, axis_rule: front_normal, open: 0.005, words: [button, power button, speed button], sources: [A3], common_sense: true}
      - {primary: rotor, anchor: fan frame, partnet_label: rotor, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [rotor, blades, blade, propeller, fan blades], sources: [A3], common_sense: true}
      - {primary: slider, anchor: fan frame, partnet_label: slider, action: slide, joint: prismatic, axis_rule: shared_edge, open: 0.02, words: [slider, speed slider], sources: [A3], common_sense: true}
  - name: faucet
    partnet: Faucet
    evidence: full
    prior: 84
    synonyms: [faucet, tap, mixer tap, water tap, spigot, sink faucet]
    relations:
      - {primary: handle, anchor: faucet body, partnet_label: switch, action: rotate, joint: revolute, axis_rule: own_axis, open: 60, words: [handle, lever, switch, tap handle, faucet handle, valve, knob], sources: [OBJ, MS]}
      - {primary: spout, anchor: faucet body, partnet_label: spout, action: rotate, joint: revolute, axis_rule: own_axis, open: 45, words: [spout, nozzle, neck], sources: [MS, A3], common_sense: true}
      - {primary: stem, anchor: faucet body, partnet_label: stem, action: pull, joint: prismatic, axis_rule: front_normal, open: 0.05, words: [stem, sprayer, pull-out sprayer, pull-down sprayer, hose head, spray head], sources: [OBJ, MS]}
  - name: folding chair
    partnet: FoldingChair
    evidence: labels
    prior: 26
    synonyms: [folding chair, foldable chair, camp chair, deck chair]
    relations:
      - {primary: seat, anchor: leg, partnet_label: seat, action: lift, joint: revolute, axis_rule: shared_edge, open: 90, words: [seat], sources: [A3], common_sense: true}
      - {primary: leg, anchor: fixed leg, partnet_label: leg, action: rotate, joint: revolute, axis_rule: shared_edge, open: 30, words: [leg, legs, frame], sources: [A3], common_sense: true}
  - name: globe
    partnet: Globe
    evidence: labels
    prior: 61
    synonyms: [globe, world globe, terrestrial globe]
    relations:
      - {primary: sphere, anchor: globe frame, partnet_label: sphere, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [sphere, ball, earth, world, globe sphere], sources: [A3], common_sense: true}
      - {primary: circle, anchor: globe frame, partnet_label: circle, action: rotate, joint: revolute, axis_rule: own_axis, open: 45, words: [circle, ring, meridian, meridian ring, arc], sources: [A3], common_sense: true}
  - name: kettle
    partnet: Kettle
    evidence: thin
    prior: 29
    synonyms: [kettle, electric kettle, teakettle, tea kettle]
    relations:
      - {primary: lid, anchor: kettle body, partnet_label: lid, action: lift, joint: prismatic, axis_rule: front_normal, open: 0.03, words: [lid, cover, top], sources: [OBJ]}
      - {primary: rotating lid, anchor: kettle body, partnet_label: rotation_lid, action: lift, joint: revolute, axis_rule: shared_edge, open: 80, words: [rotating lid, hinged lid, flip lid, flip-top lid], sources: [A3], common_sense: true}
      - {primary: lever, anchor: kettle body, partnet_label: lever, action: press, joint: revolute, axis_rule: shared_edge, open: 20, words: [lever, switch, power switch, on switch], sources: [A3], common_sense: true}
      - {primary: button, anchor: kettle body, partnet_label: button, action: press, joint: prismatic, axis_rule: front_normal, open: 0.004, words: [button, lid release button, release button], sources: [A3], common_sense: true}
      - {primary: handle, anchor: kettle body, partnet_label: handle, action: lift, joint: revolute, axis_rule: shared_edge, open: 90, words: [handle, folding handle], sources: [A3], common_sense: true}
  - name: keyboard
    partnet: Keyboard
    evidence: labels
    prior: 37
    synonyms: [keyboard, computer keyboard, keypad]
    relations:
      - {primary: key, anchor: keyboard base, partnet_label: key, action: press, joint: prismatic, axis_rule: front_normal, open: 0.003, words: [key, keys, space bar, spacebar, enter key, button], sources: [A3], common_sense: true}
      - {primary: tilt leg, anchor: keyboard base, partnet_label: tilt_leg, action: rotate, joint: revolute, axis_rule: shared_edge, open: 60, words: [tilt leg, tilt legs, leg, legs, foot, feet, kickstand], sources: [A3], common_sense: true}
  - name: kitchen pot
    partnet: KitchenPot
    evidence: thin
    prior: 25
    synonyms: [kitchen pot, pot, saucepan, cooking pot, stockpot, casserole, pan]
    relations:
      - {primary: lid, anchor: pot body, partnet_label: lid, action: lift, joint: prismatic, axis_rule: front_normal, open: 0.10, words: [lid, cover, top], sources: [OBJ], note: "PartNet-Mobility pot lids slide off vertically"}
      - {primary: button, anchor: pot body, partnet_label: button, action: press, joint: prismatic, axis_rule: front_normal, open: 0.004, words: [button, release button], sources: [A3], common_sense: true}
      - {primary: slider, anchor: pot body, partnet_label: slider, action: slide, joint: prismatic, axis_rule: shared_edge, open: 0.02, words: [slider, vent slider, steam vent], sources: [A3], common_sense: true}
  - name: knife
    partnet: Knife
    evidence: labels
    prior: 44
    synonyms: [knife, pocket knife, folding knife, utility knife, box cutter, penknife, jackknife]
    relations:
      - {primary: rotating blade, anchor: knife body, partnet_label: rotation_blade, action: rotate, joint: revolute, axis_rule: shared_edge, open: 180, words: [rotating blade, folding blade, blade], sources: [A3], common_sense: true}
      - {primary: sliding blade, anchor: knife body, partnet_label: translation_blade, action: slide, joint: prismatic, axis_rule: shared_edge, open: 0.03, words: [sliding blade, retractable blade, cutter blade, blade], sources: [A3], common_sense: true}
  - name: lamp
    partnet: Lamp
    evidence: labels
    prior: 45
    synonyms: [lamp, desk lamp, table lamp, floor lamp, reading lamp, light]
    relations:
      - {primary: button, anchor: lamp base, partnet_label: button, action: press, joint: prismatic, axis_rule: front_normal, open: 0.004, words: [button, power button, light button], sources: [A3], common_sense: true}
      - {primary: toggle button, anchor: lamp base, partnet_label: toggle_button, action: press, joint: revolute, axis_rule: shared_edge, open: 15, words: [toggle button, toggle, switch, light switch, rocker switch], sources: [A3], common_sense: true}
      - {primary: rotating bar, anchor: lamp base, partnet_label: rotation_bar, action: rotate, joint: revolute, axis_rule: shared_edge, open: 30, words: [rotating bar, arm, lamp arm, bar, neck], sources: [RG], common_sense: true, note: "RoboGen chains bar -> bar -> head"}
      - {primary: head, anchor: rotating bar, partnet_label: head, action: rotate, joint: revolute, axis_rule: shared_edge, open: 30, words: [head, lamp head, shade, lampshade, lamp shade], sources: [RG], common_sense: true}
      - {primary: sliding bar, anchor: lamp base, partnet_label: translation_bar, action: slide, joint: prismatic, axis_rule: shared_edge, open: 0.10, words: [sliding bar, telescopic bar, telescoping pole, pole], sources: [A3], common_sense: true}
      - {primary: lever, anchor: lamp base, partnet_label: lever, action: press, joint: revolute, axis_rule: shared_edge, open: 20, words: [lever], sources: [A3], common_sense: true}
      - {primary: fastener, anchor: lamp base, partnet_label: fastener, action: twist, joint: revolute, axis_rule: own_axis, open: 90, words: [fastener, clamp knob, wing nut, thumb screw], sources: [A3], common_sense: true}
      - {primary: fastener connector, anchor: lamp base, partnet_label: fastener_connector, action: rotate, joint: revolute, axis_rule: own_axis, open: 45, words: [fastener connector, connector, joint], sources: [A3], common_sense: true}
  - name: laptop
    partnet: Laptop
    evidence: full
    prior: 48
    synonyms: [laptop, notebook computer, notebook, macbook, portable computer, computer, chromebook]
    relations:
      - {primary: screen, anchor: base, partnet_label: screen, action: rotate, joint: revolute, axis_rule: shared_edge, open: 60, words: [screen, lid, display, monitor, top half, cover], sources: [OBJ], note: "opens 90..179 deg (median 138); the default target is 60 deg from closed"}
  - name: lighter
    partnet: Lighter
    evidence: labels
    prior: 28
    synonyms: [lighter, cigarette lighter, zippo]
    relations:
      - {primary: lid, anchor: lighter body, partnet_label: rotation_lid, action: lift, joint: revolute, axis_rule: shared_edge, open: 90, words: [lid, cap, cover, top], sources: [A3], common_sense: true}
      - {primary: button, anchor: lighter body, partnet_label: button, action: press, joint: prismatic, axis_rule: front_normal, open: 0.003, words: [button, igniter, ignition button, trigger], sources: [A3], common_sense: true}
      - {primary: wheel, anchor: lighter body, partnet_label: wheel, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [wheel, flint wheel, spark wheel, striker wheel], sources: [A3], common_sense: true}
      - {primary: rotating button, anchor: lighter body, partnet_label: rotation_button, action: press, joint: revolute, axis_rule: shared_edge, open: 15, words: [rotating button, rocker button, lever button], sources: [A3], common_sense: true}
      - {primary: connector, anchor: lighter body, partnet_label: connector, action: rotate, joint: revolute, axis_rule: shared_edge, open: 30, words: [connector, hinge, neck], sources: [A3], common_sense: true}
  - name: microwave
    partnet: Microwave
    evidence: full
    prior: 13
    synonyms: [microwave, microwave oven, microwaves]
    relations:
      - {primary: door handle, anchor: microwave body, partnet_label: door, action: rotate, joint: revolute, axis_rule: far_edge_of_front, hinge: vertical, open: 60, words: [door, door handle, handle, front door, glass door], sources: [OBJ], note: "tables: 0..90 deg (span 90-110); 60 deg default"}
      - {primary: button, anchor: microwave body, partnet_label: button, action: press, joint: prismatic, axis_rule: front_normal, open: 0.004, words: [button, start button, door button, release button, keypad], sources: [OBJ]}
      - {primary: knob, anchor: microwave body, partnet_label: knob, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [knob, dial, timer knob, timer dial, timer], sources: [OBJ]}
      - {primary: tray, anchor: microwave body, partnet_label: rotation_tray, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [tray, turntable, glass tray, rotating plate, plate], sources: [OBJ]}
  - name: mouse
    partnet: Mouse
    evidence: labels
    prior: 14
    synonyms: [mouse, computer mouse]
    relations:
      - {primary: button, anchor: mouse body, partnet_label: button, action: press, joint: prismatic, axis_rule: front_normal, open: 0.002, words: [button, left button, right button, click], sources: [A3], common_sense: true}
      - {primary: wheel, anchor: mouse body, partnet_label: wheel, action: rotate, joint: revolute, axis_rule: own_axis, open: 30, words: [wheel, scroll wheel, scroller], sources: [A3], common_sense: true}
      - {primary: ball, anchor: mouse body, partnet_label: ball, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [ball, trackball, roller ball], sources: [A3], common_sense: true}
  - name: oven
    partnet: Oven
    evidence: thin
    prior: 27
    synonyms: [oven, stove, range, cooker, toaster oven, wall oven]
    relations:
      - {primary: door handle, anchor: oven body, partnet_label: door, action: pull, joint: revolute, axis_rule: far_edge_of_front, hinge: bottom, open: 70, words: [door, door handle, handle, oven door], sources: [OBJ], note: "horizontal hinge at the bottom (the front edge farthest from the horizontal handle); tables 0..90 deg"}
      - {primary: tray, anchor: oven body, partnet_label: translation_tray, action: pull, joint: prismatic, axis_rule: front_normal, open: 0.25, words: [tray, rack, baking tray, oven rack, shelf, baking sheet], sources: [OBJ]}
      - {primary: knob, anchor: oven body, partnet_label: knob, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [knob, dial, burner knob, temperature knob, stove knob], sources: [RG]}
      - {primary: button, anchor: oven body, partnet_label: button, action: press, joint: prismatic, axis_rule: front_normal, open: 0.004, words: [button, start button, power button], sources: [A3], common_sense: true}
  - name: pen
    partnet: Pen
    evidence: thin
    prior: 48
    synonyms: [pen, ballpoint pen, ballpoint, marker, felt pen, fountain pen]
    relations:
      - {primary: cap, anchor: pen body, partnet_label: cap, action: pull, joint: prismatic, axis_rule: front_normal, open: 0.05, words: [cap, lid, top], sources: [OBJ]}
      - {primary: button, anchor: pen body, partnet_label: button, action: press, joint: prismatic, axis_rule: front_normal, open: 0.003, words: [button, clicker, plunger, push button, click button], sources: [A3], common_sense: true}
  - name: phone
    partnet: Phone
    evidence: labels
    prior: 17
    synonyms: [phone, telephone, cell phone, cellphone, mobile phone, flip phone, smartphone, handset]
    relations:
      - {primary: rotating lid, anchor: phone base, partnet_label: rotation_lid, action: rotate, joint: revolute, axis_rule: shared_edge, open: 150, words: [rotating lid, flip lid, flip cover, lid, top half, screen half], sources: [A3], common_sense: true}
      - {primary: sliding lid, anchor: phone base, partnet_label: translation_lid, action: slide, joint: prismatic, axis_rule: shared_edge, open: 0.04, words: [sliding lid, slide cover, sliding cover, slider keyboard], sources: [A3], common_sense: true}
      - {primary: button, anchor: phone base, partnet_label: button, action: press, joint: prismatic, axis_rule: front_normal, open: 0.002, words: [button, key, keys, call button, power button], sources: [A3], common_sense: true}
      - {primary: rotating button, anchor: phone base, partnet_label: rotation_button, action: press, joint: revolute, axis_rule: shared_edge, open: 15, words: [rotating button, rocker button, volume rocker], sources: [A3], common_sense: true}
      - {primary: slider, anchor: phone base, partnet_label: slider, action: slide, joint: prismatic, axis_rule: shared_edge, open: 0.005, words: [slider, mute switch, silent switch, switch], sources: [A3], common_sense: true}
  - name: pliers
    partnet: Pliers
    evidence: labels
    prior: 25
    synonyms: [pliers, plier, pincers, tongs, wire cutter]
    relations:
      - {primary: leg, anchor: fixed leg, partnet_label: leg, action: rotate, joint: revolute, axis_rule: shared_edge, open: 30, words: [leg, handle, handles, jaw, jaws, arm], sources: [A3], common_sense: true}
      - {primary: blade, anchor: fixed leg, partnet_label: rotation_blade, action: rotate, joint: revolute, axis_rule: shared_edge, open: 30, words: [blade, cutting blade, cutter], sources: [A3], common_sense: true}
  - name: printer
    partnet: Printer
    evidence: labels
    prior: 29
    synonyms: [printer, laser printer, inkjet printer, copier]
    relations:
      - {primary: drawer handle, anchor: printer body, partnet_label: drawer, action: pull, joint: prismatic, axis_rule: front_normal, open: 0.15, words: [drawer, drawer handle, paper tray, paper drawer, tray, cassette], sources: [A3], common_sense: true}
      - {primary: button, anchor: printer body, partnet_label: button, action: press, joint: prismatic, axis_rule: front_normal, open: 0.003, words: [button, print button, power button, start button], sources: [A3], common_sense: true}
      - {primary: knob, anchor: printer body, partnet_label: knob, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [knob, dial, roller knob], sources: [A3], common_sense: true}
      - {primary: slider, anchor: printer body, partnet_label: slider, action: slide, joint: prismatic, axis_rule: shared_edge, open: 0.03, words: [slider, paper guide, guide], sources: [A3], common_sense: true}
      - {primary: toggle button, anchor: printer body, partnet_label: toggle_button, action: press, joint: revolute, axis_rule: shared_edge, open: 15, words: [toggle button, toggle, power switch, switch], sources: [A3], common_sense: true}
  - name: refrigerator
    partnet: Refrigerator
    evidence: thin
    prior: 43
    synonyms: [refrigerator, fridge, freezer, icebox, fridge-freezer, refridgerator]
    relations:
      - {primary: door handle, anchor: refrigerator body, partnet_label: door, action: rotate, joint: revolute, axis_rule: far_edge_of_front, hinge: vertical, open: 80, words: [door, door handle, handle, freezer door, fridge door], sources: [OBJ], note: "tables: 0..180 deg; 80 deg default"}
  - name: remote
    partnet: Remote
    evidence: thin
    prior: 49
    synonyms: [remote, remote control, tv remote, controller, clicker]
    relations:
      - {primary: button, anchor: remote base, partnet_label: button, action: press, joint: prismatic, axis_rule: front_normal, open: 0.002, words: [button, power button, key, channel button, volume button], sources: [OBJ]}
      - {primary: knob, anchor: remote base, partnet_label: knob, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [knob, dial, jog wheel, wheel], sources: [A3], common_sense: true}
      - {primary: rotating button, anchor: remote base, partnet_label: rotation_button, action: press, joint: revolute, axis_rule: shared_edge, open: 15, words: [rotating button, rocker button, rocker], sources: [A3], common_sense: true}
  - name: safe
    partnet: Safe
    evidence: full
    prior: 30
    synonyms: [safe, strongbox, vault, safe box, lockbox]
    relations:
      - {primary: door handle, anchor: safe body, partnet_label: door, action: rotate, joint: revolute, axis_rule: far_edge_of_front, hinge: vertical, open: 70, words: [door, door handle, safe door, front door], sources: [OBJ], note: "tables: 0..170 deg (span 159-190)"}
      - {primary: handle, anchor: door, partnet_label: handle, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [handle, lever, lock handle, handle wheel, spoke wheel, bolt handle], sources: [OBJ], note: "turns on the door to retract the bolts"}
      - {primary: knob, anchor: door, partnet_label: knob, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [knob, dial, combination dial, combination lock, lock dial], sources: [OBJ]}
      - {primary: button, anchor: door, partnet_label: button, action: press, joint: prismatic, axis_rule: front_normal, open: 0.003, words: [button, keypad, key, keypad button], sources: [OBJ]}
  - name: scissors
    partnet: Scissors
    evidence: thin
    prior: 46
    synonyms: [scissors, shears, scissor]
    relations:
      - {primary: leg, anchor: fixed leg, partnet_label: leg, action: rotate, joint: revolute, axis_rule: shared_edge, open: 34, words: [leg, blade, blades, handle, handles, finger loop], sources: [OBJ]}
  - name: stapler
    partnet: Stapler
    evidence: thin
    prior: 23
    synonyms: [stapler, staple gun]
    relations:
      - {primary: lid, anchor: stapler base, partnet_label: lid, action: lift, joint: revolute, axis_rule: shared_edge, open: 90, words: [lid, top, arm, head, cover, top arm], sources: [OBJ], note: "tables: 0..132 deg (span 118-201)"}
      - {primary: stapler body, anchor: lid, partnet_label: stapler_body, action: lift, joint: revolute, axis_rule: shared_edge, open: 60, words: [stapler body, magazine, staple magazine, staple tray, body], sources: [OBJ], note: "chain base -> lid -> body"}
  - name: cabinet
    partnet: StorageFurniture
    evidence: full
    prior: 345
    synonyms: [cabinet, storagefurniture, storage furniture, cupboard, wardrobe, closet, dresser, sideboard, chest of drawers, bookcase, bookshelf, nightstand, locker, filing cabinet, armoire, credenza, commode]
    relations:
      - {primary: door handle, anchor: cabinet body, partnet_label: rotation_door, action: rotate, joint: revolute, axis_rule: far_edge_of_front, hinge: vertical, open: 70, words: [door, door handle, handle, cabinet door, cupboard door, doors, hinged door], sources: [OBJ], note: "tables: 0..91 deg (span 90-95)"}
      - {primary: drawer handle, anchor: cabinet body, partnet_label: drawer, action: pull, joint: prismatic, axis_rule: front_normal, open: 0.20, words: [drawer, drawer handle, drawers, top drawer, bottom drawer, middle drawer, drawer pull, drawer front], sources: [OBJ]}
      - {primary: sliding door, anchor: cabinet body, partnet_label: translation_door, action: slide, joint: prismatic, axis_rule: shared_edge, open: 0.30, words: [sliding door, slider door, sliding panel, glass slider], sources: [A3], common_sense: true}
      - {primary: board, anchor: cabinet body, partnet_label: board, action: lift, joint: revolute, axis_rule: shared_edge, open: 90, words: [board, flap, fold-down flap, drop-down board, desk flap, fall front], sources: [A3], common_sense: true}
      - {primary: caster, anchor: cabinet body, partnet_label: caster, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [caster, castor], sources: [A3], common_sense: true}
      - {primary: wheel, anchor: cabinet body, partnet_label: wheel, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [wheel, wheels], sources: [A3], common_sense: true}
  - name: suitcase
    partnet: Suitcase
    evidence: full
    prior: 24
    synonyms: [suitcase, luggage, trolley case, travel case, carry-on, briefcase, baggage]
    relations:
      - {primary: lid, anchor: suitcase body, partnet_label: lid, action: lift, joint: revolute, axis_rule: shared_edge, open: 90, words: [lid, top, cover, top half, shell], sources: [OBJ], note: "tables: 0..180 deg (span 90-180)"}
      - {primary: sliding handle, anchor: suitcase body, partnet_label: translation_handle, action: pull, joint: prismatic, axis_rule: front_normal, open: 0.30, words: [sliding handle, telescopic handle, telescoping handle, trolley handle, extendable handle, pull handle, handle], sources: [A3], common_sense: true}
      - {primary: rotating handle, anchor: suitcase body, partnet_label: rotation_handle, action: lift, joint: revolute, axis_rule: shared_edge, open: 90, words: [rotating handle, carry handle, carrying handle, handle, grip], sources: [OBJ]}
      - {primary: lock, anchor: suitcase body, partnet_label: lock, action: rotate, joint: revolute, axis_rule: shared_edge, open: 90, words: [lock, latch, clasp], sources: [OBJ]}
      - {primary: button, anchor: suitcase body, partnet_label: button, action: press, joint: prismatic, axis_rule: front_normal, open: 0.005, words: [button, release button, handle button], sources: [OBJ]}
      - {primary: wheel, anchor: suitcase body, partnet_label: wheel, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [wheel, wheels], sources: [A3], common_sense: true}
      - {primary: caster, anchor: suitcase body, partnet_label: caster, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [caster, castor, spinner wheel], sources: [A3], common_sense: true}
  - name: switch
    partnet: Switch
    evidence: thin
    prior: 70
    synonyms: [switch, light switch, wall switch, switch panel, dimmer, power switch]
    relations:
      - {primary: toggle button, anchor: switch frame, partnet_label: toggle_button, action: press, joint: revolute, axis_rule: shared_edge, open: 13, words: [toggle button, toggle, rocker, rocker switch, paddle, button], sources: [OBJ]}
      - {primary: slider, anchor: switch frame, partnet_label: slider, action: slide, joint: prismatic, axis_rule: shared_edge, open: 0.03, words: [slider, dimmer slider, slide], sources: [OBJ]}
      - {primary: button, anchor: switch frame, partnet_label: button, action: press, joint: prismatic, axis_rule: front_normal, open: 0.003, words: [push button, button], sources: [A3], common_sense: true}
      - {primary: knob, anchor: switch frame, partnet_label: knob, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [knob, dimmer knob, dial], sources: [A3], common_sense: true}
      - {primary: lever, anchor: switch frame, partnet_label: lever, action: pull, joint: revolute, axis_rule: shared_edge, open: 30, words: [lever, breaker lever, handle], sources: [A3], common_sense: true}
  - name: table
    partnet: Table
    evidence: full
    prior: 95
    synonyms: [table, desk, workbench, writing desk, coffee table, side table, dining table, bench]
    relations:
      - {primary: drawer handle, anchor: table top, partnet_label: drawer, action: pull, joint: prismatic, axis_rule: front_normal, open: 0.15, words: [drawer, drawer handle, drawers, desk drawer, table drawer, handle, drawer pull], sources: [OBJ]}
      - {primary: door handle, anchor: table top, partnet_label: door, action: rotate, joint: revolute, axis_rule: far_edge_of_front, hinge: vertical, open: 70, words: [door, door handle, cabinet door, side door], sources: [OBJ]}
      - {primary: rotating board, anchor: table top, partnet_label: board, action: lift, joint: revolute, axis_rule: shared_edge, open: 90, words: [rotating board, drop leaf, leaf, flap, folding leaf, hinged board, board], sources: [OBJ]}
      - {primary: sliding board, anchor: table top, partnet_label: board, action: pull, joint: prismatic, axis_rule: front_normal, open: 0.20, words: [sliding board, pull-out board, pull-out shelf, keyboard tray, extension, slide-out shelf], sources: [A3], common_sense: true}
      - {primary: handle, anchor: table top, partnet_label: handle, action: rotate, joint: revolute, axis_rule: shared_edge, open: 45, words: [hinged handle, folding handle, crank, crank handle], sources: [A3], common_sense: true}
      - {primary: caster, anchor: table top, partnet_label: caster, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [caster, castor], sources: [A3], common_sense: true}
      - {primary: wheel, anchor: table top, partnet_label: wheel, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [wheel, wheels], sources: [A3], common_sense: true}
  - name: toaster
    partnet: Toaster
    evidence: full
    prior: 25
    synonyms: [toaster, bread toaster, pop-up toaster]
    relations:
      - {primary: slider, anchor: toaster body, partnet_label: slider, action: press, joint: prismatic, axis_rule: shared_edge, open: 0.05, words: [slider, lever, toaster lever, carriage lever, handle], sources: [OBJ], note: "pushing the lever down is the positive (open) sense"}
      - {primary: knob, anchor: toaster body, partnet_label: knob, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [knob, dial, browning knob, timer knob], sources: [OBJ]}
      - {primary: button, anchor: toaster body, partnet_label: button, action: press, joint: prismatic, axis_rule: front_normal, open: 0.003, words: [button, cancel button, defrost button, bagel button], sources: [OBJ]}
      - {primary: slot, anchor: toaster body, partnet_label: slot, action: pull, joint: prismatic, axis_rule: front_normal, open: 0.05, words: [slot, crumb tray, tray], sources: [OBJ]}
  - name: toilet
    partnet: Toilet
    evidence: thin
    prior: 69
    synonyms: [toilet, commode toilet, loo, wc, lavatory, water closet]
    relations:
      - {primary: seat lid, anchor: toilet body, partnet_label: lid, action: lift, joint: revolute, axis_rule: shared_edge, open: 80, words: [seat lid, lid, toilet lid, cover, seat cover], sources: [OBJ], note: "tables: 0..95 deg (span 90-100)"}
      - {primary: seat, anchor: toilet body, partnet_label: seat, action: lift, joint: revolute, axis_rule: shared_edge, open: 80, words: [seat, toilet seat, ring], sources: [OBJ]}
      - {primary: button, anchor: toilet body, partnet_label: button, action: press, joint: prismatic, axis_rule: front_normal, open: 0.01, words: [button, flush button, flush], sources: [OBJ]}
      - {primary: lever, anchor: toilet body, partnet_label: lever, action: press, joint: revolute, axis_rule: shared_edge, open: 30, words: [lever, flush lever, flush handle, handle], sources: [OBJ]}
      - {primary: pump lid, anchor: toilet body, partnet_label: pump_lid, action: press, joint: prismatic, axis_rule: front_normal, open: 0.01, words: [pump lid, tank lid, cistern lid, pump], sources: [OBJ]}
      - {primary: knob, anchor: toilet body, partnet_label: knob, action: rotate, joint: revolute, axis_rule: own_axis, open: 45, words: [knob, valve knob], sources: [A3], common_sense: true}
  - name: trash can
    partnet: TrashCan
    evidence: thin
    prior: 70
    synonyms: [trash can, trashcan, garbage can, waste bin, bin, dustbin, wastebasket, rubbish bin, trash bin, pedal bin, litter bin]
    relations:
      - {primary: lid, anchor: trash can body, partnet_label: lid, action: lift, joint: revolute, axis_rule: shared_edge, open: 90, words: [lid, cover, top, flap], sources: [OBJ], note: "tables: 0..181 deg (span 180-270)"}
      - {primary: foot pad, anchor: trash can body, partnet_label: foot_pad, action: press, joint: revolute, axis_rule: shared_edge, open: 33, words: [foot pad, pedal, foot pedal, step pedal], sources: [OBJ]}
      - {primary: sliding lid, anchor: trash can body, partnet_label: lid, action: slide, joint: prismatic, axis_rule: shared_edge, open: 0.15, words: [sliding lid, sliding top], sources: [A3], common_sense: true}
      - {primary: cover lid, anchor: trash can body, partnet_label: cover_lid, action: lift, joint: prismatic, axis_rule: front_normal, open: 0.10, words: [cover lid, lift-off lid, removable lid, inner lid], sources: [A3], common_sense: true}
      - {primary: door, anchor: trash can body, partnet_label: door, action: rotate, joint: revolute, axis_rule: far_edge_of_front, open: 70, words: [door, front door, cabinet door], sources: [A3], common_sense: true}
      - {primary: drawer handle, anchor: trash can body, partnet_label: drawer, action: pull, joint: prismatic, axis_rule: front_normal, open: 0.20, words: [drawer, drawer handle, pull-out bin, inner bin], sources: [A3], common_sense: true}
      - {primary: handle, anchor: trash can body, partnet_label: handle, action: lift, joint: revolute, axis_rule: shared_edge, open: 90, words: [handle, carry handle], sources: [A3], common_sense: true}
      - {primary: wheel, anchor: trash can body, partnet_label: wheel, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [wheel, wheels], sources: [OBJ]}
  - name: usb
    partnet: USB
    evidence: labels
    prior: 51
    synonyms: [usb, usb stick, usb drive, flash drive, thumb drive, memory stick, pen drive, usb key]
    relations:
      - {primary: lid, anchor: usb body, partnet_label: lid, action: pull, joint: prismatic, axis_rule: front_normal, open: 0.02, words: [lid, cap, cover], sources: [A3], common_sense: true}
      - {primary: swivel cover, anchor: usb body, partnet_label: usb_rotation, action: rotate, joint: revolute, axis_rule: own_axis, open: 180, words: [swivel cover, swivel, rotating cover, usb rotation, metal cover], sources: [A3], common_sense: true}
      - {primary: handle, anchor: usb body, partnet_label: handle, action: rotate, joint: revolute, axis_rule: shared_edge, open: 90, words: [handle, ring, lanyard loop, keyring loop], sources: [A3], common_sense: true}
  - name: washing machine
    partnet: WashingMachine
    evidence: thin
    prior: 17
    synonyms: [washing machine, washer, washingmachine, laundry machine, clothes washer, front loader, washer-dryer]
    relations:
      - {primary: door handle, anchor: washing machine body, partnet_label: door, action: rotate, joint: revolute, axis_rule: far_edge_of_front, hinge: vertical, open: 90, words: [door, door handle, handle, porthole, porthole door, drum door, lid], sources: [OBJ], note: "tables: 0..103 deg (span 98-108)"}
      - {primary: knob, anchor: washing machine body, partnet_label: knob, action: rotate, joint: revolute, axis_rule: own_axis, open: 90, words: [knob, dial, program dial, program knob, selector], sources: [OBJ]}
      - {primary: button, anchor: washing machine body, partnet_label: button, action: press, joint: prismatic, axis_rule: front_normal, open: 0.003, words: [button, start button, power button], sources: [OBJ]}
  - name: window
    partnet: Window
    evidence: thin
    prior: 58
    synonyms: [window, casement, windowpane, skylight]
    relations:
      - {primary: rotating window, anchor: window frame, partnet_label: rotation_window, action: rotate, joint: revolute, axis_rule: far_edge_of_front, open: 60, words: [rotating window, casement window, hinged window, sash, window sash, pane, window handle, handle, casement], sources: [OBJ], note: "tables: 0..133 deg (span 90-176)"}
      - {primary: sliding window, anchor: window frame, partnet_label: translation_window, action: slide, joint: prismatic, axis_rule: shared_edge, open: 0.30, words: [sliding window, sliding sash, sliding pane, sash window, slider window, slider], sources: [OBJ]}
