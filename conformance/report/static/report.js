/* Enhancement only: a summary computed from the rows, a list of links to the rows with findings,
   the "only rows with findings" filter, click-to-select, and sorting the table of runs. The page
   reads the same without it (the table then stays in run order). */
(function(){
  var body=document.body;
  var rows=document.querySelectorAll('.row');
  var exchanges=document.querySelectorAll('.row.exchange').length;
  var programs=document.querySelectorAll('.row.program').length;
  var failing=[];
  rows.forEach(function(r){var v=r.getAttribute('data-verdict');if(v&&v!=='PASS'&&v!=='INAPPLICABLE'){failing.push(r);}});
  /* A row's key within its run: the exchange number, p + /arcs/event sequence, c + /mm/connection sequence. */
  function key(r){
    if(r.hasAttribute('data-exchange')){return [r.getAttribute('data-exchange'),'exchange '+r.getAttribute('data-exchange')];}
    if(r.hasAttribute('data-program')){var s=r.getAttribute('data-program');
      return ['p'+s,'program event '+s+' ('+r.getAttribute('data-name')+')'];}
    var c=r.getAttribute('data-connection-sequence');return ['c'+c,'connection '+r.getAttribute('data-event')];
  }
  var nav=document.getElementById('failing-nav');
  failing.forEach(function(r){
    var run=r.closest('section.run');var name=run?run.getAttribute('data-run'):'';var k=key(r);
    var li=document.createElement('li');var a=document.createElement('a');
    a.href='#'+r.id;a.className='failing-link';
    a.setAttribute('data-target',name+'#'+k[0]);
    a.textContent=name+' '+k[1]+': '+r.getAttribute('data-rules');
    li.appendChild(a);nav.appendChild(li);
  });
  document.getElementById('js-summary').textContent=
    exchanges+' exchanges, '+programs+' program events, '+failing.length+' with findings';
  document.getElementById('only-failing').addEventListener('change',function(e){
    body.classList.toggle('only-failing',e.target.checked);});
  rows.forEach(function(r){r.addEventListener('click',function(){r.classList.toggle('selected');});});
  /* Table of runs: a header's button sorts by its column (ascending, then descending); rows that
     compare equal keep their order. Each cell carries its sort key in data-sort. */
  document.querySelectorAll('table.sortable').forEach(function(table){
    var heads=table.querySelectorAll('thead th');
    heads.forEach(function(th,col){
      var button=th.querySelector('button');if(!button){return;}
      button.addEventListener('click',function(){
        var dir=th.getAttribute('aria-sort')==='ascending'?'descending':'ascending';
        heads.forEach(function(h){h.setAttribute('aria-sort','none');});
        th.setAttribute('aria-sort',dir);
        var numeric=th.getAttribute('data-type')==='number';
        var tbody=table.tBodies[0];
        var list=Array.prototype.slice.call(tbody.rows);
        list.sort(function(a,b){
          var x=a.cells[col].getAttribute('data-sort')||'',y=b.cells[col].getAttribute('data-sort')||'';
          var c=numeric?Number(x)-Number(y):x.localeCompare(y);
          return dir==='ascending'?c:-c;});
        list.forEach(function(r){tbody.appendChild(r);});
      });
    });
  });
  body.setAttribute('data-js','ready');
  body.setAttribute('data-failing',String(failing.length));
})();
