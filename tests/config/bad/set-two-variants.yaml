# set: pack.amount.porosity=0.4
# error: --set pack.amount.porosity=0.4: pack.amount
# Switching an externally tagged variant needs the whole section: --set 'pack.amount={porosity: 0.4}'.
pack:
  amount:
    count: 2000
