# Domain: IKEA Kallax shelf drawer insert. The front panel lies face down on the bench and is
# the base everything is fixed to; the drawer is turned right side up at the end.
# Effects list the canonical step first, then irregular steps real demonstrations show.
schema_version: "1.0"
kind: domain
name: ikea_kallax_drawer
description: IKEA Kallax drawer (front, two sides, bottom, back panel, pins)
dataset: ikea_asm
furniture: Kallax_Shelf_Drawer
fps: 25
min_frames: 8
anchor: front_panel
objects:
  front_panel:
    count: 1
    description: "the drawer front; the base the drawer is built on"
    states:
      - {label: free}
      - {label: in hand}
      - {label: right side up}
    initial: [free, in hand]
  side_panel:
    count: 2
    description: "left and right drawer sides (side_panel#1, side_panel#2)"
    states:
      - {label: free}
      - {label: in hand}
      - {label: aligned, related: front_panel}
      - {label: attached, related: front_panel}
    initial: [free, in hand]
  bottom_panel:
    count: 1
    description: "the drawer bottom, slid into the side grooves"
    states:
      - {label: free}
      - {label: in hand}
      - {label: inserted, related: front_panel}
    initial: [free, in hand]
  back_panel:
    count: 1
    description: "the drawer back"
    states:
      - {label: free}
      - {label: in hand}
      - {label: attached, related: front_panel}
    initial: [free, in hand]
  pin:
    count: 3
    description: "locking pins through the back panel (pin#1..pin#3)"
    states:
      - {label: free}
      - {label: in hand}
      - {label: inserted, related: front_panel}
    initial: [free]
actions:
  pick_up:
    description: "take a part (taking a fitted part off again counts too)"
    roles: {part: [front_panel, side_panel, bottom_panel, back_panel, pin]}
    moving: [part]
    effects:
      part: {free: in hand, in hand: in hand, aligned: in hand, attached: in hand, inserted: in hand}
    class_effects:
      pin:
        part: {free: in hand, in hand: in hand}
    primitive: pick
    min_frames: 6
  lay_down:
    description: "put a held part down on the bench"
    roles: {part: [front_panel, side_panel, bottom_panel, back_panel]}
    moving: [part]
    effects:
      part: {in hand: free, aligned: free, attached: free, inserted: free}
    primitive: place
    min_frames: 6
  align:
    description: "put the side panel's holes on the front panel's dowels"
    roles: {part: [side_panel], base: [front_panel]}
    moving: [part]
    effects:
      part: {in hand: aligned, free: aligned, attached: aligned, aligned: aligned}
    primitive: align
    min_frames: 6
  attach:
    description: "press a side panel or the back panel home"
    roles: {part: [side_panel, back_panel], base: [front_panel]}
    moving: [part]
    effects:
      part: {aligned: attached, in hand: attached, free: attached, attached: attached}
    class_effects:
      back_panel:
        part: {in hand: attached, free: attached, attached: attached}
    primitive: attach
    min_frames: 8
  slide_in:
    description: "slide the bottom panel into the side grooves"
    roles: {part: [bottom_panel], base: [front_panel]}
    moving: [part]
    effects:
      part: {in hand: inserted, free: inserted, inserted: inserted}
    primitive: slide
    min_frames: 8
  insert:
    description: "push a pin through the back panel into a side panel"
    roles: {part: [pin], base: [front_panel]}
    moving: [part]
    effects:
      part: {in hand: inserted, free: inserted, inserted: inserted}
    primitive: insert
    min_frames: 6
  turn_upright:
    description: "turn the finished drawer right side up"
    roles: {part: [front_panel]}
    moving: [part]
    effects:
      part: {free: right side up, in hand: right side up, right side up: right side up}
    primitive: flip
    min_frames: 8
labels:
  pick up front panel: {action: pick_up, roles: {part: front_panel}}
  pick up side panel: {action: pick_up, roles: {part: side_panel}}
  pick up bottom panel: {action: pick_up, roles: {part: bottom_panel}}
  pick up back panel: {action: pick_up, roles: {part: back_panel}}
  pick up pin: {action: pick_up, roles: {part: pin}}
  lay down front panel: {action: lay_down, roles: {part: front_panel}}
  lay down side panel: {action: lay_down, roles: {part: side_panel}}
  lay down bottom panel: {action: lay_down, roles: {part: bottom_panel}}
  lay down back panel: {action: lay_down, roles: {part: back_panel}}
  align side panel holes with front panel dowels: {action: align, roles: {part: side_panel, base: front_panel}}
  attach drawer side panel: {action: attach, roles: {part: side_panel, base: front_panel}}
  attach drawer back panel: {action: attach, roles: {part: back_panel, base: front_panel}}
  slide bottom of drawer: {action: slide_in, roles: {part: bottom_panel, base: front_panel}}
  insert drawer pin: {action: insert, roles: {part: pin, base: front_panel}}
  position the drawer right side up: {action: turn_upright, roles: {part: front_panel}}
background: [NA, other]
foreign:
  - align leg screw with table thread
  - attach shelf to table
  - flip shelf
  - flip table
  - flip table top
  - lay down leg
  - lay down shelf
  - lay down table top
  - pick up leg
  - pick up shelf
  - pick up table top
  - push table
  - push table top
  - rotate table
  - spin leg
  - tighten leg
goal:  # the finished drawer stands right side up: sides and back pressed home, the bottom slid
  # in, and at least one locking pin through the back panel
  front_panel: {states: [right side up]}
  side_panel: {states: [attached]}
  bottom_panel: {states: [inserted]}
  back_panel: {states: [attached]}
  pin: {states: [inserted], count: 1}
