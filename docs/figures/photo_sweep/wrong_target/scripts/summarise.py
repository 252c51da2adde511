import sys, re
for path in sys.argv[1:]:
    rows = [l.split("|") for l in open(path) if re.match(r"^\d", l)]
    n = {}
    for r in rows:
        state = r[10].split()[0]
        tgt_found = r[4].split()[1] == "11"
        et = [float(x) for x in r[6].split()] if tgt_found else None
        tip_found = r[1].split()[1] == "11"
        ep = [float(x) for x in r[3].split()] if tip_found else None
        k = n.setdefault(state, dict(frames=0, tgt_wrong=0, tgt_right=0, tgt_lost=0, tgt_err=[], tip_ok=0, tip_lost=0, tip_err=[]))
        k["frames"] += 1
        if tgt_found:
            k["tgt_wrong" if max(et) > 5 else "tgt_right"] += 1; k["tgt_err"] += et
        else:
            k["tgt_lost"] += 1
        if tip_found:
            k["tip_ok"] += 1; k["tip_err"].append(max(ep))
        else:
            k["tip_lost"] += 1
    for s, k in sorted(n.items()):
        print(path, "state", s, {a: b for a, b in k.items() if not a.endswith("err")},
              "target err px %.1f-%.1f" % (min(k["tgt_err"]), max(k["tgt_err"])) if k["tgt_err"] else "",
              "tip worse-eye err px max %.1f" % max(k["tip_err"]) if k["tip_err"] else "")
    print(path, "3-D error first/last [mm]:", rows[0][-1].strip(), rows[-1][-1].strip())
