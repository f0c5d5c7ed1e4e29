"""A synthetic LAS 2.0 log's text for the tests: one well, 0.1-m rows of depth, WOB, surface
torque, rotary speed, ROP and bit size (the channels a depth replay needs)."""


def las_text(well: str, rows: list[str], start_m: float = 1000.0) -> str:
    """The header for len(rows) rows from start_m at 0.1 m, then the rows ("depth wob_kN
    torque_kNm rpm rop_m_h bit_mm")."""
    stop_m = start_m + 0.1 * (len(rows) - 1)
    return f"""~VERSION INFORMATION
 VERS.   2.0 : CWLS LOG ASCII STANDARD - VERSION 2.0
 WRAP.   NO  : ONE LINE PER DEPTH STEP
~WELL INFORMATION
 STRT.M   {start_m:.1f} :
 STOP.M   {stop_m:.1f} :
 STEP.M   0.1 :
 NULL.    -999.25 :
 WELL.    {well} : WELL
~CURVE INFORMATION
 DEPT.M   : measured depth
 WOB.KN   : weight on bit
 TORQUE.KN.M : surface torque
 RPM.RPM  : surface rotary speed
 ROP.M/HR : rate of penetration
 BS.MM    : bit size
~ASCII
""" + "\n".join(rows) + "\n"
