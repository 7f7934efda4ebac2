# Start or end of one grasp sequence. MSOM nodes reset their context at START (thesis
# 3.2.2: the context is reset per sequence) and publish the final code at END. The motor
# node sends START with the first step's state, END as soon as the policy is done (so the
# final codes come at once), and RESULT after the object has been held (success). A grasp
# given up after its START is closed with ABANDONED: every node frees what it held for it
# and publishes no final code.

uint8 PHASE_START = 0
uint8 PHASE_END = 1
uint8 PHASE_RESULT = 2      # after END: the grasp is judged; success set, steps as in END
uint8 PHASE_ABANDONED = 3   # the grasp was given up (reason says why); no END follows

uint8 GRASP_POWER = 0       # whole hand around a can
uint8 GRASP_SIDE = 1        # thumb pad against the index side, on a flat card
uint8 GRASP_PRECISION = 2   # thumb, index and middle tips on a small ball

uint8 ACTOR_SELF = 0        # the robot performs the grasp
uint8 ACTOR_OTHER = 1       # the demonstrator performs it; the robot only sees it

std_msgs/Header header      # stamp: simulation time: START the first step's state, END and
                            # RESULT the last step's state (its inputs lie in [START, END])
uint8 phase                 # one of the PHASE_* constants
uint8 grasp                 # one of the GRASP_* constants
uint8 actor                 # ACTOR_SELF or ACTOR_OTHER
uint16 perspective          # viewing angle in degrees: 0, 90, 180 or 270
uint32 sequence_id          # unique per sequence within a run, > 0
uint32 steps                # END, RESULT: number of control steps in the sequence; START: 0
bool success                # RESULT: object lifted >= 5 cm and held >= 1 s; START, END: false
string reason               # ABANDONED: why the grasp was given up; empty otherwise
