"""``motor``: the DC motor of every joint (electrical constants and the driver's limits)."""



from legsim.core.config.base import (
    Num,
    Section,
    field,
)


class MotorConfig(Section):
    resistance: Num = field(0.6, "ohm", "armature resistance R", gt=0, le=100)
    inductance: Num = field(5.0e-4, "H", "armature inductance L (seed 000 §3.1.3)", gt=0, le=1)
    kt: Num = field(0.125, "N*m/A", "motor torque constant Kt (motor side)", gt=0, le=10)
    ke: Num = field(0.125, "V*s/rad", "back-EMF constant Ke (motor side)", gt=0, le=10)
    supply_voltage: Num = field(24.0, "V", "driver supply voltage limit +-V", gt=0, le=1000)
    current_limit: Num = field(28.0, "A", "driver current limit +-I", gt=0, le=1000)
