# naomi's lines in English, keyed by id (the interaction machine says ids, never text).
# A value is one line or a list of variants (one is picked at random each time).
# {fields} are filled in by the machine: {movement} is a movement's spoken name
# ("big wave"), {n} a number. Every id and field here must exist in pt.yaml too.

greet:
  - "Hello! I can see you. Let's play! Move your arms and I will copy you."
  - "Hi there! I can see you now. Move your arms and I'll do the same."
calibrate: "Can you put both arms up, with your elbows bent, like this? Hold it still for a moment."
user_lost: "Oh! Where did you go? Come back in front of me so I can see you."
query_watch:
  - "Show me!"
  - "Okay, show me! I'm watching."
recognized:
  - "I know this one! It's {movement}! Look, I can do it too."
  - "Yes! That's {movement}! Watch me do it."
unknown: "I don't know this movement. Will you teach me? Say start when you are ready."
teach_intro: "Great, teach me a new movement! Say start when you are ready, and stop when you finish."
demo_start:
  - "I'm watching!"
  - "Go! I'm watching you."
demo_stop:
  - "Thank you! That was number {n}. Show me again, or say done."
  - "Got it, that was number {n}! Say start to show me again, or say done."
demo_too_short: "That was very quick, I couldn't see it well. Let's try again. Say start when you are ready."
learning: "Let me think about it..."
ask_name: "What shall we call this movement? Say: call it, and then its name."
learned: "I learned {movement}! Look, I can do it now."
named: "Okay! This movement is called {movement}."
kinesthetic_start: "My arms are soft now. Move them gently to show me the movement, and say stop when you finish."
kinesthetic_stop: "Thank you! That was number {n}. You can show me again: say start. Or say done."
show:
  - "Here is {movement}!"
  - "Watch me do {movement}!"
show_unknown: "Hmm, I don't know {movement} yet. You can teach me!"
cancelled: "Okay, never mind. Let's keep playing!"
timeout: "I waited a long time, so let's just play. Move your arms and I will copy you."
estop: "I stopped. I won't move until you say continue."
resumed: "Okay, I can move again!"
error: "Oops, something went wrong. Let's try again."
nothing_seen: "I couldn't see you move. Let's try again!"
busy: "Wait a moment, I'm still busy."
goodbye_user: "Bye bye! It was fun playing with you."
confirm:
  - "Is it {movement}?"
  - "Hmm, I think I know it. Is it {movement}?"
confirmed:
  - "Yes, {movement}! Look, I can do it too."
  - "I thought so! {movement}! Watch me do it."
confirm_no: "Oh, then I don't know this one yet. Will you teach me? Say start when you are ready."
demo_disagrees: "Hmm, number {n} looked different from the others, so I left it out. Show me the same movement again: say start."
demo_left_out: "Hmm, number {n} looked different from the others, so I left it out. I will learn from the others."
motion_failed: "Oops, I couldn't do {movement} just now."
robot_missing: "I can see you, but I can't move yet: my body is not connected. Please wait for me."
robot_lost: "Oh no, I can't feel my body. Please wait, I'll be back soon."
robot_back: "I'm back! Move your arms and I'll copy you."
bad_name: "I didn't catch that name. Say: call it, and then a name made of words."
hint_stopped: "I'm stopped. Say continue, and then ask me again."
hint_yes_no: "Is it {movement}? Please say yes or no."
hint_no_user: "I can't see you yet. Stand in front of me, please."
hint_teach_first: "To teach me a movement, say: learn this movement."
hint_show_first: "Show me the movement first: say start, then stop when you finish."
hint_recording: "I'm watching! Say stop when you finish."
hint_teaching: "We are learning a new movement now. Say start, stop or done, or say cancel."
hint_name: "I'll ask you for a name when you teach me a new movement."
# the copy-me game
game_intro: "Let's play copy me! I show you a movement, then you do it just like me."
game_watch:
  - "Watch me! This is {movement}."
  - "Look carefully: {movement}!"
game_your_turn:
  - "Now you! Copy me!"
  - "Your turn! Do it like me!"
game_great:
  - "Wow! Just like me! You're a star!"
  - "Perfect! That was exactly like me!"
game_good:
  - "Very good! That was really close!"
  - "Nice one! Almost just like me!"
game_try:
  - "Good try! Let's do another one!"
  - "Well done for trying! Let's keep going!"
game_not_seen: "I couldn't see you copy that one. Let's try the next!"
game_over: "That was fun! We played {n} movements. Great job!"
game_stopped: "Okay, we stop the game. Let's keep playing!"
game_unavailable: "I don't know a movement to play copy me with yet. Teach me one!"
hint_game: "We are playing copy me! Watch me and copy me, or say: end the game."
hint_playing: "We are already playing copy me!"
hint_no_game: "We are not playing copy me now. Say: let's play copy me."
